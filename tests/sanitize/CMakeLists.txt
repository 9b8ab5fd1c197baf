# Sanitizer builds of a meaningful subset (scripts/test --sanitize, outside
# CI): a full ASan build of the engine costs too much on 2 cores, so only
# the code that takes client input or is shared between threads is built:
#   mg_asan_units (ASan + UBSan): submit checks, upload gate, SQLite store,
#     event hub, capture/calibration parsers, the registration report
#     reader, tokens, data-dir lock (registration links in: the submit
#     checks call ValidateRegistrationOptions).
#   mg_tsan_units (TSan): event hub, upload gate and the store under racing
#     inserts; no LibTorch threads (they give TSan false reports).
# A project of its own so that it never shares the main build's objects.
cmake_minimum_required(VERSION 3.18)
project(mgsanitize LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
get_filename_component(MG_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
set(THREADS_PREFER_PTHREAD_FLAG ON)
find_package(Threads REQUIRED)
find_package(Torch REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco)
find_package(PkgConfig REQUIRED)
pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(GTest REQUIRED)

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

set(MG_THREADED_SOURCES
  ${MG_PROTO_CC}
  ${MG_ROOT}/server/events/event_archive.cc
  ${MG_ROOT}/server/events/event_hub.cc
  ${MG_ROOT}/server/store/job_sql.cc
  ${MG_ROOT}/server/store/quotas.cc
  ${MG_ROOT}/server/store/sqlite_job_store.cc
  ${MG_ROOT}/server/upload/upload_gate.cc
  ${MG_ROOT}/server/util/error_reason.cc
  ${MG_ROOT}/server/util/files.cc)
set(MG_THREADED_TESTS
  ${MG_ROOT}/tests/service/event_hub_test.cc
  ${MG_ROOT}/tests/service/store_admission_test.cc
  ${MG_ROOT}/tests/service/upload_gate_test.cc)

function(mg_sanitized target flags)
  target_include_directories(${target} PRIVATE ${MG_ROOT} ${MG_PROTO_OUT})
  target_compile_options(${target} PRIVATE ${flags} -fno-omit-frame-pointer
                         -g -O1)
  target_link_options(${target} PRIVATE ${flags})
  target_compile_definitions(${target} PRIVATE
    MG_SOURCE_DIR="${MG_ROOT}" MG_BINARY_DIR="${CMAKE_BINARY_DIR}")
  target_link_libraries(${target} PRIVATE protobuf::libprotobuf
    SQLite::SQLite3 spdlog::spdlog GTest::gtest GTest::gtest_main
    Threads::Threads)
endfunction()

add_executable(mg_asan_units ${MG_THREADED_SOURCES} ${MG_THREADED_TESTS}
  ${MG_ROOT}/core/engine/capture.cc
  ${MG_ROOT}/core/engine/sha256.cc
  ${MG_ROOT}/core/io/capture_io.cc
  ${MG_ROOT}/core/io/cv_tensor.cc
  ${MG_ROOT}/core/io/image_io.cc
  ${MG_ROOT}/core/io/registration/blur_estimate.cc
  ${MG_ROOT}/core/io/registration/calibration.cc
  ${MG_ROOT}/core/io/registration/corner_matching.cc
  ${MG_ROOT}/core/io/registration/frame_geometry.cc
  ${MG_ROOT}/core/io/registration/photo_io.cc
  ${MG_ROOT}/core/io/registration/rectify.cc
  ${MG_ROOT}/core/io/registration/register.cc
  ${MG_ROOT}/core/io/registration/report_json.cc
  ${MG_ROOT}/core/io/registration/report_reader.cc
  ${MG_ROOT}/core/io/registration/tag_detector.cc
  ${MG_ROOT}/server/api/auth.cc
  ${MG_ROOT}/server/api/request_hash.cc
  ${MG_ROOT}/server/app/data_dir_lock.cc
  ${MG_ROOT}/server/jobs/job_options.cc
  ${MG_ROOT}/server/upload/image_header.cc
  ${MG_ROOT}/server/upload/upload_receiver.cc
  ${MG_ROOT}/server/util/utf8.cc
  ${MG_ROOT}/tests/io/capture_io_test.cc
  ${MG_ROOT}/tests/registration/report_json_test.cc
  ${MG_ROOT}/tests/service/submit_checks_test.cc)
mg_sanitized(mg_asan_units
  "-fsanitize=address,undefined;-fno-sanitize-recover=undefined")
target_compile_options(mg_asan_units PRIVATE ${TORCH_CXX_FLAGS})
target_link_libraries(mg_asan_units PRIVATE ${TORCH_LIBRARIES} ${OpenCV_LIBS}
  nlohmann_json::nlohmann_json gRPC::grpc++ OpenSSL::Crypto
  PkgConfig::APRILTAG)

add_executable(mg_tsan_units ${MG_THREADED_SOURCES} ${MG_THREADED_TESTS})
mg_sanitized(mg_tsan_units "-fsanitize=thread")
