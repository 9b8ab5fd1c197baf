// Small synthetic scenes for optimiser tests: 7 flash views over a square.
#pragma once

#include <torch/torch.h>

#include <cmath>

#include "core/engine/capture.h"
#include "core/engine/flash_renderer.h"

namespace mg::testing {

// Seven collocated camera/flash positions ~17 cm above a 6.8 cm square (the
// layout of cards-blue); `views` rows are taken from the front.
inline Lighting SevenLights(int64_t views = 7) {
  const double pos[7][3] = {{1.0, 0.3, 16.7},   {3.0, 3.4, 16.4},
                            {-1.3, -2.1, 17.6}, {-2.1, 1.4, 18.8},
                            {2.2, -1.1, 17.0},  {0.9, 2.8, 17.2},
                            {0.5, -1.8, 17.9}};
  Lighting l;
  l.camera_pos = torch::from_blob(const_cast<double*>(&pos[0][0]), {7, 3},
                                  torch::kFloat64)
                     .clone()
                     .narrow(0, 0, views);
  l.light_pos = l.camera_pos.clone();
  l.light_power = torch::full({3}, 1500.0, torch::kFloat64);
  l.im_size_cm = 6.848;
  return l;
}

// A capture whose photos are renders of `maps` [1,9,R,R].
inline Capture RenderedCapture(const torch::Tensor& maps, int64_t views = 7) {
  Capture c;
  c.lighting = SevenLights(views);
  FlashRenderer r(c.lighting, maps.size(-1));
  torch::NoGradGuard no_grad;
  c.images = r.Render(maps)[0].contiguous();  // [N,3,R,R]
  for (int64_t i = 0; i < views; ++i) c.names.push_back(std::to_string(i));
  return c;
}

// Smooth procedural maps (encoded, in range): varying albedo, bumps, a
// glossy stripe.
inline torch::Tensor ProceduralMaps(int64_t res) {
  auto y = torch::linspace(-1, 1, res).view({res, 1}).expand({res, res});
  auto x = torch::linspace(-1, 1, res).view({1, res}).expand({res, res});
  auto dif_r = 0.2 * torch::sin(3 * x) - 0.1;
  auto dif_g = 0.3 * torch::cos(2 * y) - 0.3;
  auto dif_b = 0.1 * x * y;
  auto nx = 0.25 * torch::sin(4 * x);
  auto ny = 0.25 * torch::cos(3 * y);
  auto rgh = -0.3 + 0.4 * (x > 0).to(torch::kFloat32);
  auto spe = -0.6 + 0.2 * y;
  return torch::stack({dif_r, dif_g, dif_b, nx, ny, rgh, spe, spe, spe})
      .unsqueeze(0)
      .contiguous();
}

inline double Rmse(const torch::Tensor& a, const torch::Tensor& b) {
  return std::sqrt((a - b).pow(2).mean().item<double>());
}

}  // namespace mg::testing
