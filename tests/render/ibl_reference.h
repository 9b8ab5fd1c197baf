// Brute-force Monte-Carlo reference for the image-based-lighting tests: the
// reflected radiance of one shading point, integrated over the hemisphere
// of its normal with jittered, stratified cosine-weighted directions, the
// public BRDF written out here in float64 (docs/maps.md, independent of
// core/engine/microfacet.h) and the environment looked up at the nearest
// texel of the full-resolution map.
#pragma once

#include <torch/torch.h>

#include <cmath>

namespace mg::testing {

struct ShadingCase {
  double normal[3];
  double view[3];
  double diffuse[3];
  double specular[3];
  double roughness;  // linear r, alpha = r^2
};

// Unit vector of `v`.
inline torch::Tensor Unit(const double v[3]) {
  auto t = torch::tensor({v[0], v[1], v[2]}, torch::kFloat64);
  return t / t.norm();
}

// Reflected radiance [3] of `c` under `radiance` [3,H,2H] (layout of
// core/engine/environment_map.h), with grid x grid samples.
inline torch::Tensor ReferenceRadiance(const torch::Tensor& radiance,
                                       const ShadingCase& c, int64_t grid,
                                       uint64_t seed = 7) {
  const auto f64 = torch::kFloat64;
  auto env = radiance.to(f64);
  const int64_t h = env.size(1), w = env.size(2);
  auto n = Unit(c.normal), v = Unit(c.view);
  // Frame around n: any tangent perpendicular to it.
  auto helper = std::abs(c.normal[2]) < 0.9 * n.norm().item<double>()
                    ? torch::tensor({0.0, 0.0, 1.0}, f64)
                    : torch::tensor({1.0, 0.0, 0.0}, f64);
  auto t = torch::cross(helper, n, 0);
  t = t / t.norm();
  auto b = torch::cross(n, t, 0);
  auto diffuse = torch::tensor({c.diffuse[0], c.diffuse[1], c.diffuse[2]}, f64);
  auto spec = torch::tensor({c.specular[0], c.specular[1], c.specular[2]}, f64);
  const double alpha = c.roughness * c.roughness;
  const double a2 = alpha * alpha;
  const double k = alpha / 2 + 1e-6;
  const double nv = std::max(0.0, (n * v).sum().item<double>());
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  auto sum = torch::zeros({3}, f64);
  // Rows of the grid in chunks, each chunk a flat batch of directions.
  constexpr int64_t kRows = 64;
  auto cols = torch::arange(grid, f64).view({1, grid});
  for (int64_t row = 0; row < grid; row += kRows) {
    const int64_t rows = std::min(kRows, grid - row);
    auto base = (row + torch::arange(rows, f64)).view({rows, 1});
    auto u1 = ((base + torch::rand({rows, grid}, gen, f64)) / grid).view({-1});
    auto u2 = ((cols + torch::rand({rows, grid}, gen, f64)) / grid).view({-1});
    // Cosine-weighted: pdf = (n.l) / pi.
    auto r = u1.sqrt();
    auto phi = 2 * M_PI * u2;
    auto cz = (1 - u1).clamp_min(0).sqrt();
    auto l = (r * phi.cos()).view({1, -1}) * t.view({3, 1}) +
             (r * phi.sin()).view({1, -1}) * b.view({3, 1}) +
             cz.view({1, -1}) * n.view({3, 1});  // [3,G]
    auto nl = (l * n.view({3, 1})).sum(0).clamp_min(0);
    auto hv = l + v.view({3, 1});
    hv = hv / hv.norm(2, 0, true);
    auto nh = (hv * n.view({3, 1})).sum(0).clamp_min(0);
    auto vh = (hv * v.view({3, 1})).sum(0).clamp_min(0);
    auto d = nh * nh * (a2 - 1) + 1;
    auto D = a2 / (M_PI * d * d + 1e-6);
    auto fw = torch::pow(2.0, (-5.55473 * vh - 6.98316) * vh);
    auto F = spec.view({3, 1}) + (1 - spec.view({3, 1})) * fw.view({1, -1});
    auto G = nv / (nv * (1 - k) + k) * (nl / (nl * (1 - k) + k));
    auto fs = D * G / (4 * nv * nl + 1e-6) * F;  // [3,G]
    auto fd = (diffuse / M_PI * (1 - spec)).view({3, 1});
    // Nearest texel of the direction.
    auto theta = torch::acos(l[2].clamp(-1, 1));
    auto az = torch::remainder(torch::atan2(l[1], l[0]) / (2 * M_PI), 1.0);
    auto i = (theta / M_PI * h).floor().clamp(0, h - 1).to(torch::kLong);
    auto j = (az * w).floor().clamp(0, w - 1).to(torch::kLong);
    auto lookup = env.view({3, -1}).index_select(1, i * w + j);  // [3,G]
    sum += (lookup * (fd + fs)).sum(1) * M_PI;  // f L (n.l) / pdf
  }
  return sum / static_cast<double>(grid * grid);
}

}  // namespace mg::testing
