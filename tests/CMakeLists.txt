# One GoogleTest binary per folder: tests/<area>/*.cc -> test_<area>.
# tests/fixtures/ holds generators run at test time (not a test binary).
include(GoogleTest)
file(GLOB MG_TEST_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${MG_TEST_DIRS})
  get_filename_component(area ${dir} NAME)
  if(IS_DIRECTORY ${dir} AND NOT area STREQUAL "fixtures")
    file(GLOB srcs CONFIGURE_DEPENDS ${dir}/*.cc)
    if(srcs)
      add_executable(test_${area} ${srcs})
      target_link_libraries(test_${area} PRIVATE mg_io GTest::gtest
                            GTest::gmock GTest::gtest_main)
      if(TARGET mg_service AND area MATCHES "^(service|deploy)$")
        target_link_libraries(test_${area} PRIVATE mg_service)
      endif()
      if(area STREQUAL "service")
        target_link_libraries(test_${area} PRIVATE mg_client)
      endif()
      target_precompile_headers(test_${area} REUSE_FROM mg_engine)
      target_compile_definitions(test_${area} PRIVATE
        MG_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
        MG_BINARY_DIR="${CMAKE_BINARY_DIR}")
      gtest_discover_tests(test_${area} DISCOVERY_TIMEOUT 60
                           PROPERTIES LABELS ${area})
    endif()
  endif()
endforeach()
