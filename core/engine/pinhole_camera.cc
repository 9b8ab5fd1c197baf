#include "core/engine/pinhole_camera.h"

#include <torch/torch.h>

#include <cmath>

namespace mg {

PinholeCamera PinholeCamera::LookingAtOrigin(double tilt_deg,
                                             double distance_cm,
                                             double fov_deg) {
  const double tilt = tilt_deg * M_PI / 180;
  // On the host in float64; the IBL renderer casts its rays once.
  const auto host_opts = torch::TensorOptions().dtype(torch::kFloat64);
  PinholeCamera c;
  c.position = torch::tensor(
      {0.0, -distance_cm * std::sin(tilt), distance_cm * std::cos(tilt)},
      host_opts);
  c.forward = torch::tensor({0.0, std::sin(tilt), -std::cos(tilt)}, host_opts);
  c.right = torch::tensor({1.0, 0.0, 0.0}, host_opts);
  c.up = torch::tensor({0.0, std::cos(tilt), std::sin(tilt)}, host_opts);
  c.tan_half_fov = std::tan(fov_deg * M_PI / 360);
  return c;
}

torch::Tensor PinholeCamera::Rays(int64_t resolution) const {
  auto k = torch::arange(resolution, forward.options());
  auto s = ((k + 0.5) / static_cast<double>(resolution) * 2 - 1) *
           tan_half_fov;                 // [R], -1..1 across the frame
  auto x = s.view({1, 1, resolution});   // columns
  auto y = -s.view({1, resolution, 1});  // rows, top = +up
  auto dirs = forward.view({3, 1, 1}) + x * right.view({3, 1, 1}) +
              y * up.view({3, 1, 1});  // [3,R,R]
  return dirs / dirs.norm(2, 0, true);
}

}  // namespace mg
