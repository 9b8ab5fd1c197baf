# Generated C++ messages and gRPC stubs for the API -> static lib mg_proto.
# Outputs land in ${CMAKE_BINARY_DIR}/proto/<package path>, so code includes
# "proto/materialgan/v1/materialgan.grpc.pb.h".
set(MG_PROTO_FILES
    materialgan/v1/materialgan.proto
    grpc/health/v1/health.proto
    google/rpc/status.proto
    google/rpc/error_details.proto)
set(MG_PROTO_OUT ${CMAKE_BINARY_DIR}/proto)
find_program(MG_GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)

set(MG_PROTO_SOURCES)
foreach(proto ${MG_PROTO_FILES})
  string(REGEX REPLACE "\\.proto$" "" stem ${proto})
  set(outs ${MG_PROTO_OUT}/${stem}.pb.cc ${MG_PROTO_OUT}/${stem}.pb.h
           ${MG_PROTO_OUT}/${stem}.grpc.pb.cc ${MG_PROTO_OUT}/${stem}.grpc.pb.h)
  add_custom_command(
    OUTPUT ${outs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${MG_PROTO_OUT}
    COMMAND protobuf::protoc
            --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
            --cpp_out=${MG_PROTO_OUT}
            --grpc_out=${MG_PROTO_OUT}
            --plugin=protoc-gen-grpc=${MG_GRPC_CPP_PLUGIN}
            ${CMAKE_CURRENT_SOURCE_DIR}/${proto}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${proto}
    COMMENT "protoc ${proto}"
    VERBATIM)
  list(APPEND MG_PROTO_SOURCES ${MG_PROTO_OUT}/${stem}.pb.cc
       ${MG_PROTO_OUT}/${stem}.grpc.pb.cc)
endforeach()

add_library(mg_proto STATIC ${MG_PROTO_SOURCES})
target_include_directories(mg_proto PUBLIC ${MG_PROTO_OUT} ${CMAKE_BINARY_DIR})
target_link_libraries(mg_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
# Generated code is not ours to warn about.
target_compile_options(mg_proto PRIVATE -w)

# The whole API as one FileDescriptorSet, for tools that speak gRPC without
# generated code (grpcurl -protoset, Envoy transcoding, dynamic clients).
set(MG_DESCRIPTOR_SET ${CMAKE_BINARY_DIR}/mgserve.pb)
list(TRANSFORM MG_PROTO_FILES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/
     OUTPUT_VARIABLE MG_PROTO_PATHS)
add_custom_command(
  OUTPUT ${MG_DESCRIPTOR_SET}
  COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
          --include_imports --descriptor_set_out=${MG_DESCRIPTOR_SET}
          ${MG_PROTO_PATHS}
  DEPENDS ${MG_PROTO_PATHS}
  COMMENT "protoc descriptor set mgserve.pb"
  VERBATIM)
add_custom_target(mg_descriptor_set ALL DEPENDS ${MG_DESCRIPTOR_SET})
include(GNUInstallDirs)
install(FILES ${MG_DESCRIPTOR_SET} DESTINATION ${CMAKE_INSTALL_DATADIR}/mgserve)

# buf (npm @bufbuild/buf, installed by scripts/setup) checks the API's style
# and that it stays compatible with proto/api-baseline.binpb (proto/buf.yaml).
set(MG_BUF ${CMAKE_CURRENT_SOURCE_DIR}/../node_modules/.bin/buf)
add_test(NAME Proto.BufLint COMMAND ${MG_BUF} lint ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME Proto.BufBreaking
         COMMAND ${MG_BUF} breaking ${CMAKE_CURRENT_SOURCE_DIR} --against
                 ${CMAKE_CURRENT_SOURCE_DIR}/api-baseline.binpb)
set_tests_properties(Proto.BufLint Proto.BufBreaking PROPERTIES LABELS proto)
