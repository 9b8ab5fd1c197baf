#include "tools/mgrender/presets.h"

#include <torch/torch.h>

namespace mg {

std::vector<std::string> PresetNames() { return {"grid3x3", "overhead"}; }

std::string PresetHelp() {
  return "grid3x3: 9 flashes whose highlights fall on a 3x3 grid in the "
         "public capture order (top-left first); overhead: one flash above "
         "the centre";
}

StatusOr<Lighting> PresetLighting(const std::string& name,
                                  const PresetParams& params) {
  std::vector<double> xyz;
  if (name == "grid3x3") {
    // A collocated flash mirrors onto the point below it, so the flashes
    // sit above the centres of the 3x3 tiles, rows from the top (+y).
    const double step = params.im_size_cm / 3;
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) {
        xyz.insert(xyz.end(),
                   {(col - 1) * step, (1 - row) * step, params.height_cm});
      }
    }
  } else if (name == "overhead") {
    xyz = {0, 0, params.height_cm};
  } else {
    return InvalidArgumentError("unknown preset '" + name + "'");
  }
  if (!(params.im_size_cm > 0) || !(params.height_cm > 0) ||
      !(params.light_power > 0)) {
    return InvalidArgumentError("preset " + name +
                                ": size, height and power must be positive");
  }
  Lighting lighting;
  const auto n = static_cast<int64_t>(xyz.size() / 3);
  lighting.camera_pos = torch::tensor(xyz, torch::kFloat64).view({n, 3});
  lighting.light_pos = lighting.camera_pos.clone();
  lighting.light_power = torch::full({3}, params.light_power, torch::kFloat64);
  lighting.im_size_cm = params.im_size_cm;
  return lighting;
}

}  // namespace mg
