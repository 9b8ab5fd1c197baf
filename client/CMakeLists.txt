# mgclient: gRPC stubs + CLI only (no LibTorch, no OpenCV).
file(GLOB MG_CLIENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(mgclient ${MG_CLIENT_SOURCES})
target_link_libraries(mgclient PRIVATE mg_proto CLI11::CLI11)
