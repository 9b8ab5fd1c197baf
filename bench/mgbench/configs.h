// The configuration matrix: named ReconstructOptions, with every iteration
// count scaled by one common factor (1 = the real budgets).
#pragma once

#include <string>
#include <vector>

#include "core/engine/optim/reconstruct.h"

namespace mg::bench {

struct BenchConfig {
  std::string name;
  std::string description;
  ReconstructOptions options;
  bool vgg = true;  // use the model's VGG-19 when it has one
};

// public, public-persistent, public-novgg, paper, paper-persistent,
// adaptive, adaptive-novgg, perpixel.
std::vector<BenchConfig> StandardConfigs();

// Multiplies every iteration count (budgets, trials, stopping window,
// refinement) by `scale`, keeping each at least 1.
void ScaleIterations(ReconstructOptions& options, double scale);

// Comma-separated names -> configs (empty = all); unknown names are errors.
// A name may carry modifiers, "adaptive+optimizer=public+lr=0.04": the base
// config with those options changed (optimizer, schedule, decay,
// phase-steps, lr, beta1, lr-final, warmup, noise-lr, trials, min, max, window,
// tol, vgg-views), named by the whole string in bench.json.
StatusOr<std::vector<BenchConfig>> SelectConfigs(const std::string& names);

}  // namespace mg::bench
