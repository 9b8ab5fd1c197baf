// The error-against-time matrix: every selected configuration on every
// selected scene -> bench.json (+ PNG plots when built with I/O).
#pragma once

#include <torch/types.h>

#include <string>
#include <vector>

#include "bench/mgbench/bench_model.h"
#include "core/engine/status.h"

namespace mg::bench {

struct MatrixSettings {
  double scale = 1;  // common factor on every iteration count
  int scene_resolution = 256;
  RandomModelSpec generator;  // used when model_dir is empty
  std::string model_dir;
  std::string cards_dir;  // cards-blue capture; empty = skipped
  std::string scenes;   // comma list: manifold-N, procedural kinds, cards-blue
  std::string configs;  // comma list; empty = all
  int views = 7;        // synthetic scenes (last 2 held out)
  int snapshot_every = 10;  // steps between points
  int threads = 0;
  torch::Device device = torch::kCPU;  // where the jobs run
};

// Quick: 64^2 scenes, a 64^2 random generator (32 channels), 1/10 of
// every budget.
MatrixSettings QuickMatrix();
// Full: 256^2 scenes and public budgets on the public-size generator.
MatrixSettings FullMatrix();

Status RunMatrix(const MatrixSettings& settings, const std::string& out_dir);

}  // namespace mg::bench
