# Engine: LibTorch only (builds against 1.13 and 2.x, CPU or CUDA).
file(GLOB_RECURSE MG_ENGINE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/engine/*.cc)
add_library(mg_engine STATIC ${MG_ENGINE_SOURCES})
target_link_libraries(mg_engine PUBLIC ${TORCH_LIBRARIES} Threads::Threads)
target_compile_options(mg_engine PUBLIC ${TORCH_CXX_FLAGS})
# A CUDA LibTorch: GPU memory from its allocator (core/engine/device_memory.h).
if(TARGET torch_cuda)
  target_compile_definitions(mg_engine PUBLIC MG_WITH_CUDA)
endif()
# torch/torch.h costs ~20 s per translation unit; precompile it once.
target_precompile_headers(mg_engine PRIVATE <torch/torch.h>)

if(NOT MG_ENGINE_ONLY)
  # I/O: OpenCV images, map files, capture folders, registration.
  file(GLOB_RECURSE MG_IO_SOURCES CONFIGURE_DEPENDS
       ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cc)
  add_library(mg_io STATIC ${MG_IO_SOURCES})
  target_link_libraries(mg_io PUBLIC mg_engine ${OpenCV_LIBS}
                        nlohmann_json::nlohmann_json spdlog::spdlog
                        PkgConfig::APRILTAG)
  target_precompile_headers(mg_io REUSE_FROM mg_engine)

  # Glue code (tests, the tools' command lines) spends its compile time
  # optimising gtest, gRPC and CLI11 templates, not engine math, which stays
  # -O3 in the libraries: at -O1 a test file compiles in about half the time
  # (docs/testing.md, "Build time"). It needs a LibTorch PCH of its own: GCC
  # uses a PCH only at the -O level it was built with.
  add_library(mg_glue_pch STATIC ${CMAKE_CURRENT_SOURCE_DIR}/glue_pch.cc)
  target_link_libraries(mg_glue_pch PRIVATE mg_engine)
  target_compile_options(mg_glue_pch PRIVATE -O1)
  target_precompile_headers(mg_glue_pch PRIVATE <torch/torch.h>)
  function(mg_compile_as_glue target)
    target_compile_options(${target} PRIVATE -O1)
    target_precompile_headers(${target} REUSE_FROM mg_glue_pch)
  endfunction()
endif()
