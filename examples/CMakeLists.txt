# The Go example builds offline from generated code and links into Debian's
# Go sources (examples/go/prepare writes gen/go/ and vendor/ in the source
# tree, where `go run ./examples/go` looks); it also compiles the example
# once, so a broken example fails the build. Python and Node need no build
# step (their stubs come from proto/ at run time).
set(MG_GO_VENDOR ${CMAKE_SOURCE_DIR}/vendor/modules.txt)
add_custom_command(
  OUTPUT ${MG_GO_VENDOR}
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/go/prepare
  DEPENDS go/prepare go/main.go ${CMAKE_SOURCE_DIR}/go.mod
          ${CMAKE_SOURCE_DIR}/proto/materialgan/v1/materialgan.proto
  COMMENT "Go example: generated code, vendor links, compile check"
  VERBATIM)
add_custom_target(mg_go_example ALL DEPENDS ${MG_GO_VENDOR})
# The service tests run the examples (tests/service/language_examples_test.cc).
if(TARGET test_service)
  add_dependencies(test_service mg_go_example)
endif()
