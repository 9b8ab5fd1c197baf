// Small builders shared by the renderer tests.
#pragma once

#include <torch/torch.h>

#include <vector>

#include "core/engine/capture.h"

namespace mg::testing {

// Lighting from per-view camera and light rows (cm) and one RGB power.
inline Lighting MakeLighting(const std::vector<std::vector<double>>& cameras,
                             const std::vector<std::vector<double>>& lights,
                             double power, double im_size_cm) {
  auto rows = [](const std::vector<std::vector<double>>& r) {
    auto t = torch::empty({static_cast<int64_t>(r.size()), 3}, torch::kFloat64);
    for (size_t i = 0; i < r.size(); ++i) {
      for (int k = 0; k < 3; ++k) t[i][k] = r[i][k];
    }
    return t;
  };
  Lighting l;
  l.camera_pos = rows(cameras);
  l.light_pos = rows(lights);
  l.light_power = torch::full({3}, power, torch::kFloat64);
  l.im_size_cm = im_size_cm;
  return l;
}

// Encoded value t whose public decoding ((t + 1) / 2)^2.2 is `linear`.
inline double EncodeGamma(double linear) {
  return 2 * std::pow(linear, 1 / 2.2) - 1;
}

// Centre of pixel k along one axis (docs/model-format.md §6.1), cm.
inline double PixelCentre(int64_t k, int64_t res, double im_size_cm) {
  return ((k + 0.5) / res - 0.5) * im_size_cm;
}

// Constant maps [1,9,R,R] with the given encoded channel values.
inline torch::Tensor ConstantMaps(const std::vector<double>& t9, int64_t res,
                                  torch::Dtype dtype = torch::kFloat64) {
  return torch::tensor(t9, torch::kFloat64)
      .view({1, 9, 1, 1})
      .expand({1, 9, res, res})
      .to(dtype)
      .contiguous();
}

}  // namespace mg::testing
