// Random generator state dicts in the exact public key/shape layout, for
// benchmarks and tests without Python or the real checkpoint. Same recipe
// as tests/fixtures/make_tiny_model.py: raw equalised-lr values, ToRGB and
// style weights scaled so the raw output stays mostly inside [-1, 1].
#pragma once

#include <cstdint>

#include "core/engine/stylegan2/generator.h"

namespace mg::stylegan2 {

struct RandomGeneratorConfig {
  int resolution = 256;
  int max_channels = 512;
  int fmaps_base = 0;  // 0: 64 * max_channels; channels(r) = min(base/r, max)
  int w_dim = 0;       // 0: max_channels
  int z_dim = 0;       // 0: w_dim
  int mapping_width = 0;  // hidden mapping width; 0: w_dim
  int image_channels = 9;
  int mapping_layers = 8;
  uint64_t seed = 0;
};

// The public configuration is the default (256^2, 512 max, 9 channels).
StateDict RandomStateDict(const RandomGeneratorConfig& config);

// The architecture RandomStateDict(config) describes.
Architecture RandomArchitecture(const RandomGeneratorConfig& config);

}  // namespace mg::stylegan2
