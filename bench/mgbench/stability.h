// Numerical stability stress: extreme maps, light positions and powers,
// learning rates, and float32 against float64 on the same run. Counts the
// engine's non-finite events and recovered runs, and checks that no run
// ends with a non-finite map.
#pragma once

#include <string>

#include "bench/mgbench/bench_model.h"
#include "core/engine/status.h"

namespace mg::bench {

struct StabilitySettings {
  int resolution = 32;
  RandomModelSpec generator;  // tiny, same resolution
  int iterations = 60;        // per run
  int threads = 0;
};

// Returns an error when a run ends with a non-finite map (the invariant).
Status RunStability(const StabilitySettings& settings,
                    const std::string& out_dir);

}  // namespace mg::bench
