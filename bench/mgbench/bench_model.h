// Models for the benchmark when no trained weights are present: random
// generators in the public state-dict layout and a random VGG-19 in the
// torchvision layout. Timings with them are real; error values are not
// those of the trained model.
#pragma once

#include <cstdint>
#include <string>

#include "core/engine/model.h"
#include "core/engine/status.h"

namespace mg::bench {

struct RandomModelSpec {
  int resolution = 32;    // generator output side
  int max_channels = 32;  // 512 = the public architecture
  int mapping_layers = 2;
  bool vgg = false;  // attach a random torchvision-layout VGG-19
  uint64_t seed = 1;
};

StatusOr<Model> RandomModel(const RandomModelSpec& spec);

// The public architecture (256^2, 512 channels, 8 mapping layers).
RandomModelSpec PublicSizeSpec();

// He-initialised VGG-19 up to conv4_2 in the torchvision key layout.
StatusOr<std::shared_ptr<Vgg19Features>> RandomVgg(uint64_t seed);

// The real model at `dir`, or a random one when `dir` is empty. `note`
// says which, for the JSON files.
StatusOr<Model> LoadOrRandomModel(const std::string& dir,
                                  const RandomModelSpec& spec,
                                  std::string* note);

}  // namespace mg::bench
