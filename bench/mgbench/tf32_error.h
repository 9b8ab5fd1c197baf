// What TF32 does to the engine's numbers on a device, the measurement the
// TF32 default follows (docs/benchmarks.md, "GPU"): the generator and VGG
// on the device with TF32 off and on against the CPU generator and VGG, and
// the flash renderer in float32 on the device against float64 on the CPU,
// on an in-manifold scene of the full-size generator; with the speed of a
// generator + VGG forward pass under each setting -> DIR/tf32_error.json.
// On the CPU TF32 does not exist: both settings give the CPU's numbers.
#pragma once

#include <torch/types.h>

#include <string>

#include "bench/mgbench/bench_model.h"
#include "core/engine/status.h"

namespace mg::bench {

// TF32 may be the default only if, with it on, every map and render stays
// within half an 8-bit level of the reference: below what a PNG keeps.
inline constexpr double kTf32Tolerance = 0.5 / 255;

struct Tf32Settings {
  std::string model_dir;  // empty: `generator`, random
  RandomModelSpec generator;
  torch::Device device = torch::kCPU;
  int views = 9;
  int timed_passes = 5;
  uint64_t seed = 7;
};

Status RunTf32Error(const Tf32Settings& settings, const std::string& out_dir);

}  // namespace mg::bench
