#include "core/engine/studio_environment.h"

#include <torch/torch.h>

#include <cmath>

#include "core/engine/environment_map.h"

namespace mg {

namespace {

constexpr double kDeg = M_PI / 180;

struct SoftBox {
  double elevation_deg;  // above the material plane
  double azimuth_deg;    // from +x towards +y
  double half_width_deg, half_height_deg;
  double radiance;
};

// Key light near the mirror direction of a camera tilted 30-40 degrees
// (the camera sits on the -y side), a weaker fill behind the camera and a
// narrow top light.
constexpr SoftBox kBoxes[] = {
    {55, 90, 22, 12, 5.0},
    {30, -150, 15, 15, 1.5},
    {80, 0, 10, 25, 3.0},
};

// Smoothstep of t clamped to [0,1].
torch::Tensor Smooth(const torch::Tensor& t) {
  auto c = t.clamp(0, 1);
  return c * c * (3 - 2 * c);
}

// 1 inside |x| < half, 0 beyond half + soft, smooth in between.
torch::Tensor SoftStep(const torch::Tensor& x, double half, double soft) {
  return Smooth((half + soft - x.abs()) / soft);
}

// Weight [H,W] of a soft box over directions [3,H,W]: angular offsets in
// the box's own frame (horizontal and vertical tangents).
torch::Tensor BoxWeight(const torch::Tensor& dirs, const SoftBox& box) {
  const double e = box.elevation_deg * kDeg, a = box.azimuth_deg * kDeg;
  const double c[3] = {std::cos(e) * std::cos(a), std::cos(e) * std::sin(a),
                       std::sin(e)};
  const double t1[3] = {-std::sin(a), std::cos(a), 0};
  const double t2[3] = {-std::sin(e) * std::cos(a), -std::sin(e) * std::sin(a),
                        std::cos(e)};
  auto dot = [&](const double* v) {
    return dirs[0] * v[0] + dirs[1] * v[1] + dirs[2] * v[2];
  };
  auto front = dot(c);
  auto x = torch::atan2(dot(t1), front);
  auto y = torch::atan2(dot(t2), front);
  const double soft = 4 * kDeg;
  return SoftStep(x, box.half_width_deg * kDeg, soft) *
         SoftStep(y, box.half_height_deg * kDeg, soft) * (front > 0);
}

}  // namespace

torch::Tensor StudioEnvironment(int64_t height) {
  auto dirs = EquirectDirections(height);  // [3,H,W] float64
  auto z = dirs[2];
  // Dome: 0.25 at the horizon to 0.5 at the zenith, slightly cool; floor
  // 0.08, slightly warm; a 3-degree blend at the horizon.
  auto sky_weight = Smooth((z.asin() + 3 * kDeg) / (6 * kDeg));
  auto sky = 0.25 + 0.25 * z.clamp_min(0);
  auto sky_rgb =
      torch::tensor({0.9, 0.95, 1.0}, dirs.options()).view({3, 1, 1});
  auto floor_rgb =
      torch::tensor({0.08, 0.076, 0.072}, dirs.options()).view({3, 1, 1});
  auto radiance = sky_rgb * (sky * sky_weight) + floor_rgb * (1 - sky_weight);
  for (const SoftBox& box : kBoxes) {
    auto w = BoxWeight(dirs, box);
    radiance = radiance * (1 - w) + box.radiance * w;
  }
  return radiance.to(torch::kFloat32);
}

}  // namespace mg
