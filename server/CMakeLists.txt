# mg_service: everything of mgserver but main (tests link it); mgserver.
find_package(OpenSSL REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET libpq)
find_package(prometheus-cpp CONFIG REQUIRED COMPONENTS core)

file(GLOB_RECURSE MG_SERVICE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM MG_SERVICE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
add_library(mg_service STATIC ${MG_SERVICE_SOURCES})
# gRPC/protobuf carry -pthread, which would invalidate the LibTorch
# precompiled header the test binaries reuse; so they link privately (link
# only for consumers) and the generated headers' folder is exported by hand.
# No PCH here for the same reason (most of these files never see LibTorch).
target_link_libraries(mg_service PUBLIC mg_io prometheus-cpp::core
                      PRIVATE mg_proto gRPC::grpc++ gRPC::grpc++_reflection
                      SQLite::SQLite3 PkgConfig::LIBPQ OpenSSL::Crypto PkgConfig::HTTPLIB
                      CLI11::CLI11 spdlog::spdlog)
target_include_directories(mg_service PUBLIC ${CMAKE_BINARY_DIR}/proto)
# Service glue (requests, store, scheduling) at -O1, 0.91x the compile time
# of -O3 (its time goes to parsing headers): the math it calls runs in
# mg_engine, which stays -O3 (docs/testing.md, "Build time").
target_compile_options(mg_service PRIVATE -O1)
# httplib's classes change layout with these; users of httplib.h need them.
target_compile_definitions(mg_service PUBLIC CPPHTTPLIB_OPENSSL_SUPPORT
                           CPPHTTPLIB_ZLIB_SUPPORT CPPHTTPLIB_BROTLI_SUPPORT)

add_executable(mgserver main.cc)
target_compile_options(mgserver PRIVATE -O1)
# Reflection registers itself from a static initialiser: keep it linked.
target_link_libraries(mgserver PRIVATE mg_service
                      -Wl,--whole-archive gRPC::grpc++_reflection
                      -Wl,--no-whole-archive)
