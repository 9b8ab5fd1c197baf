// What each skip saves and costs: early stopping, the specular start on
// diffuse scenes, VGG in each phase, noise at the coarsest layers,
// refinement at the working resolution, registration of registered
// captures. With random weights every conclusion here is provisional.
#pragma once

#include <string>

#include "bench/mgbench/bench_model.h"
#include "core/engine/status.h"

namespace mg::bench {

struct SkipSettings {
  double scale = 0.1;  // on every iteration count, as the quick matrix
  int resolution = 64;
  RandomModelSpec generator;  // resolution overridden by `resolution`
  std::string model_dir;
  int threads = 0;
};

Status RunSkips(const SkipSettings& settings, const std::string& out_dir);

}  // namespace mg::bench
