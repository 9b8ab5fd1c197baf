# mg_client: the SubmitJob upload, shared with the service tests and
# mgloadtest. gRPC/protobuf link privately (link only for consumers) and the
# generated headers' folder is exported by hand, as for mg_service: their
# -pthread would invalidate the LibTorch precompiled header of the tests.
# The human output (job_format, transfer_progress, progress_line, widths
# and terminal styles) and error output live here too, for the client
# tests.
set(MG_CLIENT_LIB_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/upload.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/job_format.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/transfer_progress.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/error_details.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/display_width.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/terminal.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/progress_line.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/error_output.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/flag_values.cc)
add_library(mg_client STATIC ${MG_CLIENT_LIB_SOURCES})
target_link_libraries(mg_client PRIVATE mg_proto nlohmann_json::nlohmann_json)
# A command-line client: -O1 builds a little faster than -O3 (0.78x) and it
# runs no hot loops (docs/testing.md, "Build time").
target_compile_options(mg_client PRIVATE -O1)
target_include_directories(mg_client PUBLIC ${CMAKE_BINARY_DIR}/proto)

# mgclient: gRPC stubs + CLI only (no LibTorch, no OpenCV).
file(GLOB MG_CLIENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM MG_CLIENT_SOURCES ${MG_CLIENT_LIB_SOURCES})
add_executable(mgclient ${MG_CLIENT_SOURCES})
target_compile_options(mgclient PRIVATE -O1)
target_link_libraries(mgclient PRIVATE mg_client mg_proto CLI11::CLI11
                      nlohmann_json::nlohmann_json)
