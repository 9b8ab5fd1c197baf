# One GoogleTest binary per folder: tests/<area>/*.cc -> test_<area>.
# tests/fixtures/ holds generators run at test time (not a test binary) and
# the files the tests read; tests/fuzz/ is its own clang project (scripts/fuzz),
# whose committed seeds the normal build replays (fuzz_replay, below).
include(GoogleTest)
# The executables each area's tests run: building test_<area> builds them,
# so ctest never runs a stale or missing tool.
set(MG_TEST_TOOLS_service mgserver mgclient mgcost mg_fsync_log)
set(MG_TEST_TOOLS_deploy mgserver mgclient)
set(MG_TEST_TOOLS_client mgserver mgclient)
set(MG_TEST_TOOLS_bench mgbench)
set(MG_TEST_TOOLS_render mgrender)
set(MG_TEST_TOOLS_generator mgmodel)
set(MG_TEST_TOOLS_device mgrecon mgserver mgbench mgrender)
# Suites that time themselves run alone (ctest RUN_SERIAL): tests beside
# them would change the speed they measure.
set(MG_TEST_SERIAL_service "EtaAccuracy.*")
# LD_PRELOAD shim recording fsync'd paths (tests/service/durability_test.cc).
add_library(mg_fsync_log MODULE fixtures/fsync_log.cc)
target_link_libraries(mg_fsync_log PRIVATE ${CMAKE_DL_LIBS})
file(GLOB MG_TEST_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${MG_TEST_DIRS})
  get_filename_component(area ${dir} NAME)
  if(IS_DIRECTORY ${dir} AND NOT area MATCHES "^(fixtures|fuzz)$")
    file(GLOB srcs CONFIGURE_DEPENDS ${dir}/*.cc)
    if(srcs)
      add_executable(test_${area} ${srcs})
      target_link_libraries(test_${area} PRIVATE mg_io GTest::gtest
                            GTest::gmock GTest::gtest_main)
      if(TARGET mg_service AND area MATCHES "^(service|deploy|client)$")
        target_link_libraries(test_${area} PRIVATE mg_service)
      endif()
      if(area MATCHES "^(service|client)$")
        target_link_libraries(test_${area} PRIVATE mg_client)
      endif()
      if(area STREQUAL "client")
        # mgclient against a live mgserver: the service tests' helpers.
        file(GLOB helpers CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/service/*.cc)
        list(FILTER helpers EXCLUDE REGEX "_test\\.cc$")
        target_sources(test_${area} PRIVATE ${helpers})
      endif()
      if(area STREQUAL "service")
        # Raw-photo submissions use the registration tests' synthetic photos.
        target_sources(test_${area} PRIVATE
                       ${CMAKE_CURRENT_SOURCE_DIR}/registration/synthetic_capture.cc)
        target_compile_definitions(test_${area} PRIVATE
                                   MG_FSYNC_LOG_LIB="$<TARGET_FILE:mg_fsync_log>")
      endif()
      mg_compile_as_glue(test_${area})
      if(MG_TEST_TOOLS_${area})
        add_dependencies(test_${area} ${MG_TEST_TOOLS_${area}})
      endif()
      target_compile_definitions(test_${area} PRIVATE
        MG_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
        MG_BINARY_DIR="${CMAKE_BINARY_DIR}")
      # A skipped test fails: the suite installs its own dependencies
      # (scripts/setup), so a skip would only hide a missing one.
      set(others "")
      if(MG_TEST_SERIAL_${area})
        gtest_discover_tests(test_${area} DISCOVERY_TIMEOUT 60
                             TEST_FILTER "${MG_TEST_SERIAL_${area}}"
                             PROPERTIES LABELS ${area} RUN_SERIAL TRUE
                             FAIL_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
        set(others TEST_FILTER "-${MG_TEST_SERIAL_${area}}")
      endif()
      gtest_discover_tests(test_${area} DISCOVERY_TIMEOUT 60 ${others}
                           PROPERTIES LABELS ${area}
                           FAIL_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
    endif()
  endif()
endforeach()

# The tenant, quota and orphan-sweep suites once more with every server on
# PostgreSQL (MG_TEST_STORE, tests/service/harness.cc): isolation,
# idempotency keys across tenants, quotas under racing submits and the sweep
# hold on both stores.
if(TARGET test_service)
  gtest_discover_tests(test_service DISCOVERY_TIMEOUT 60
    TEST_PREFIX "OnPostgres/"
    TEST_FILTER "Tenants.*:Limits.*:HostileSubmit.*:FairShare.*:OrphanSweep.*"
    PROPERTIES LABELS service ENVIRONMENT MG_TEST_STORE=postgresql
               FAIL_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif()

# The fuzz targets' committed seeds on the normal build: every target's
# properties hold on every seed (tests/fuzz/replay_main.cc). One binary, each
# target's entry point renamed to MgFuzz_<target>.
if(TARGET mg_service)
  set(MG_FUZZ_TARGETS upload_header image_header calibration capture_json
                      registration_report torch_file)
  set(replay_sources fuzz/replay_main.cc)
  foreach(t ${MG_FUZZ_TARGETS})
    list(APPEND replay_sources fuzz/${t}_fuzzer.cc)
    set_source_files_properties(fuzz/${t}_fuzzer.cc PROPERTIES
      COMPILE_DEFINITIONS LLVMFuzzerTestOneInput=MgFuzz_${t})
  endforeach()
  add_executable(fuzz_replay ${replay_sources})
  target_link_libraries(fuzz_replay PRIVATE mg_io mg_service)
  mg_compile_as_glue(fuzz_replay)
  foreach(t ${MG_FUZZ_TARGETS})
    add_test(NAME FuzzSeeds.${t}
             COMMAND fuzz_replay ${t} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${t})
    set_tests_properties(FuzzSeeds.${t} PROPERTIES LABELS io)
  endforeach()
endif()

# scripts/mutate's list stays current: every edit still applies to this tree
# and every test it names exists (the mutation run itself is by hand).
add_test(NAME MutationList.EveryEntryAppliesAndNamesRealTests
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/scripts/mutate --check
                 ${CMAKE_BINARY_DIR})

# server/ includes point down the layers docs/architecture.md draws; the
# fixture's upward include shows that the check names one.
add_test(NAME Layering.ServerIncludesPointDown
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/scripts/check-layers
                 ${CMAKE_SOURCE_DIR})
add_test(NAME Layering.AnUpwardIncludeIsNamed
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/scripts/check-layers
                 ${CMAKE_SOURCE_DIR}/tests/fixtures/upward_include
                 ${CMAKE_SOURCE_DIR}/docs/architecture.md)
set_tests_properties(Layering.AnUpwardIncludeIsNamed PROPERTIES
  PASS_REGULAR_EXPRESSION
  "server/util/upward.h:4: includes server/jobs/scheduler.h: util \\(layer 0\\) may not include jobs \\(layer 4\\), up")
