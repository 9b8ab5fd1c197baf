# Engine: LibTorch only (builds against 1.13 and 2.x, CPU or CUDA).
file(GLOB_RECURSE MG_ENGINE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/engine/*.cc)
add_library(mg_engine STATIC ${MG_ENGINE_SOURCES})
target_link_libraries(mg_engine PUBLIC ${TORCH_LIBRARIES} Threads::Threads)
target_compile_options(mg_engine PUBLIC ${TORCH_CXX_FLAGS})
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
endif()
