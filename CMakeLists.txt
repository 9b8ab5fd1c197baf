cmake_minimum_required(VERSION 3.18)
project(mgserve VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# MG_ENGINE_ONLY builds the LibTorch engine and mgbench alone, e.g. against a
# CUDA LibTorch from a PyTorch installation (no gRPC, OpenCV or GTest needed).
option(MG_ENGINE_ONLY "Build only core/engine and the engine benchmarks" OFF)
# MG_CLIENT_ONLY builds mgclient alone, from gRPC, Protobuf, CLI11 and
# nlohmann-json (no LibTorch, OpenCV or test libraries needed).
option(MG_CLIENT_ONLY "Build only mgclient and its proto stubs" OFF)
if(MG_ENGINE_ONLY AND MG_CLIENT_ONLY)
  message(FATAL_ERROR "MG_ENGINE_ONLY and MG_CLIENT_ONLY exclude each other")
endif()

if(NOT MG_CLIENT_ONLY)
  find_package(Torch REQUIRED)
endif()
# -pthread everywhere (gRPC adds it): one flag set keeps the torch PCH valid.
set(THREADS_PREFER_PTHREAD_FLAG ON)
find_package(Threads REQUIRED)
add_compile_options(-Wall -Wextra)

include_directories(${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
# Installed files without a component are the client package's (the API's
# descriptor set); cmake/packaging.cmake names the rest.
set(CMAKE_INSTALL_DEFAULT_COMPONENT_NAME client)
configure_file(cmake/version.h.in ${CMAKE_BINARY_DIR}/generated/version.h)

if(NOT MG_ENGINE_ONLY)  # what mgclient needs: all a client-only build finds
  find_package(Protobuf REQUIRED)
  find_package(gRPC CONFIG REQUIRED)
  find_package(nlohmann_json REQUIRED)
  find_package(CLI11 REQUIRED)
endif()
if(MG_CLIENT_ONLY)
  add_subdirectory(proto)
  add_subdirectory(client)
  include(cmake/packaging.cmake)
  return()
endif()

if(NOT MG_ENGINE_ONLY)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d
                                          aruco)
  find_package(spdlog REQUIRED)
  find_package(SQLite3 REQUIRED)
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)
  enable_testing()
endif()

add_subdirectory(core)
add_subdirectory(bench)
if(NOT MG_ENGINE_ONLY)
  add_subdirectory(proto)
  add_subdirectory(tools)
  add_subdirectory(server)
  add_subdirectory(client)
  add_subdirectory(tests)
  add_subdirectory(examples)
endif()
include(cmake/packaging.cmake)
