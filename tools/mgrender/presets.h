// Named flash layouts for rendering without a capture.
#pragma once

#include <string>
#include <vector>

#include "core/engine/capture.h"
#include "core/engine/status.h"

namespace mg {

struct PresetParams {
  double im_size_cm = 10.88;  // public default: 17 cm frame * 1024 / 1600
  double height_cm = 17.0;    // a phone held ~17 cm above the material
  double light_power = 1500;  // public light_pow default
};

std::vector<std::string> PresetNames();
std::string PresetHelp();

// Collocated flash/camera positions of the named preset.
StatusOr<Lighting> PresetLighting(const std::string& name,
                                  const PresetParams& params);

}  // namespace mg
