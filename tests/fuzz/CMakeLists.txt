# libFuzzer targets for the parsers that read what clients send: the
# SubmitJob header checks, image headers, calibration files, capture JSON,
# the registration report and the torch.save reader. A project of its own (scripts/fuzz configures
# it with clang in build-fuzz/); the main build replays the committed seeds
# (fuzz_replay, tests/CMakeLists.txt).
cmake_minimum_required(VERSION 3.18)
project(mgfuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
get_filename_component(MG_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)

find_package(Torch REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Protobuf REQUIRED)
find_package(nlohmann_json REQUIRED)

# The messages alone (no gRPC stubs): the header target parses them.
set(MG_PROTO_OUT ${CMAKE_BINARY_DIR}/proto)
set(MG_PROTO_CC ${MG_PROTO_OUT}/materialgan/v1/materialgan.pb.cc)
add_custom_command(
  OUTPUT ${MG_PROTO_CC} ${MG_PROTO_OUT}/materialgan/v1/materialgan.pb.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${MG_PROTO_OUT}
  COMMAND protobuf::protoc --proto_path=${MG_ROOT}/proto
          --cpp_out=${MG_PROTO_OUT}
          ${MG_ROOT}/proto/materialgan/v1/materialgan.proto
  DEPENDS ${MG_ROOT}/proto/materialgan/v1/materialgan.proto
  VERBATIM)

set(MG_SANITIZE -fsanitize=address,undefined -fno-sanitize-recover=undefined
                -fno-omit-frame-pointer -g -O1)
# Only the files the targets reach, instrumented for coverage.
add_library(mgfuzz_code STATIC
  ${MG_PROTO_CC}
  ${MG_ROOT}/core/engine/capture.cc
  ${MG_ROOT}/core/engine/sha256.cc
  ${MG_ROOT}/core/engine/torch_file/pickle_machine.cc
  ${MG_ROOT}/core/engine/torch_file/torch_file.cc
  ${MG_ROOT}/core/engine/torch_file/zip_archive.cc
  ${MG_ROOT}/core/io/capture_io.cc
  ${MG_ROOT}/core/io/cv_tensor.cc
  ${MG_ROOT}/core/io/image_io.cc
  ${MG_ROOT}/core/io/registration/report_reader.cc
  ${MG_ROOT}/server/jobs/job_options.cc
  ${MG_ROOT}/server/upload/image_header.cc
  ${MG_ROOT}/server/upload/upload_receiver.cc
  ${MG_ROOT}/server/util/error_reason.cc
  ${MG_ROOT}/server/util/files.cc
  ${MG_ROOT}/server/util/utf8.cc)
target_include_directories(mgfuzz_code PUBLIC ${MG_ROOT} ${MG_PROTO_OUT})
target_compile_options(mgfuzz_code PUBLIC ${MG_SANITIZE} ${TORCH_CXX_FLAGS}
                       PRIVATE -fsanitize=fuzzer-no-link)
target_link_libraries(mgfuzz_code PUBLIC ${TORCH_LIBRARIES} ${OpenCV_LIBS}
                      protobuf::libprotobuf nlohmann_json::nlohmann_json)
target_link_options(mgfuzz_code PUBLIC -fsanitize=address,undefined)

foreach(target upload_header image_header calibration capture_json
               registration_report torch_file)
  add_executable(fuzz_${target} ${target}_fuzzer.cc)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${target} PRIVATE mgfuzz_code)
endforeach()
