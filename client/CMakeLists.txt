# mg_client: the SubmitJob upload, shared with the service tests and
# mgloadtest. gRPC/protobuf link privately (link only for consumers) and the
# generated headers' folder is exported by hand, as for mg_service: their
# -pthread would invalidate the LibTorch precompiled header of the tests.
add_library(mg_client STATIC ${CMAKE_CURRENT_SOURCE_DIR}/upload.cc)
target_link_libraries(mg_client PRIVATE mg_proto)
target_include_directories(mg_client PUBLIC ${CMAKE_BINARY_DIR}/proto)

# mgclient: gRPC stubs + CLI only (no LibTorch, no OpenCV).
file(GLOB MG_CLIENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM MG_CLIENT_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/upload.cc)
add_executable(mgclient ${MG_CLIENT_SOURCES})
target_link_libraries(mgclient PRIVATE mg_client mg_proto CLI11::CLI11)
