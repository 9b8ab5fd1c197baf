# populated by the bench work

# mgbench: error against time, throughput, stability and skips. Engine-only
# builds (e.g. a CUDA LibTorch on a GPU machine) leave out the I/O parts:
# plots and loading captures from PNG (MG_BENCH_IO).
file(GLOB MG_BENCH_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/mgbench/*.cc)
if(MG_ENGINE_ONLY)
  list(FILTER MG_BENCH_SOURCES EXCLUDE REGEX "/(plot|registration_cost)\\.cc$")
endif()
add_executable(mgbench ${MG_BENCH_SOURCES})
target_compile_definitions(mgbench PRIVATE
  MG_BENCH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
if(MG_ENGINE_ONLY)
  target_link_libraries(mgbench PRIVATE mg_engine)
else()
  target_link_libraries(mgbench PRIVATE mg_io)
  target_compile_definitions(mgbench PRIVATE MG_BENCH_IO)
endif()
target_precompile_headers(mgbench REUSE_FROM mg_engine)
# tests/bench runs the mgbench binary: build it first. tests/ is added after
# bench/, so the dependency is attached once the whole project is read.
function(mg_bench_attach_test)
  if(TARGET test_bench)
    add_dependencies(test_bench mgbench)
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL mg_bench_attach_test)

# A Google Benchmark suite from bench/NAME.cc, linked against LIB; it
# reuses the engine's precompiled headers, as mgbench does.
function(mg_add_gbench name lib)
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cc)
  target_link_libraries(${name} PRIVATE ${lib} benchmark::benchmark)
  target_precompile_headers(${name} REUSE_FROM mg_engine)
endfunction()

# Google Benchmark suite of the renderer (forward + backward).
if(NOT MG_ENGINE_ONLY)
  mg_add_gbench(gbench_render mg_engine)
endif()

# Google Benchmark suite of the photo registration (detection, 12 MP, noise).
if(NOT MG_ENGINE_ONLY)
  mg_add_gbench(gbench_register mg_io)
endif()

# mgloadtest: N gRPC clients submitting and watching against a local server.
if(NOT MG_ENGINE_ONLY)
  add_executable(mgloadtest ${CMAKE_CURRENT_SOURCE_DIR}/loadtest/main.cc)
  target_link_libraries(mgloadtest PRIVATE mg_client mg_proto CLI11::CLI11)
endif()

# Google Benchmark suite of the generator (forward, forward + backward).
if(NOT MG_ENGINE_ONLY)
  mg_add_gbench(gbench_generator mg_engine)
endif()

# Google Benchmark suite of the shared PostgreSQL job store (claims, events).
if(NOT MG_ENGINE_ONLY)
  mg_add_gbench(gbench_job_store mg_service)
endif()
