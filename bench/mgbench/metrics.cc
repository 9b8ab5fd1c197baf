#include "bench/mgbench/metrics.h"

#include <torch/torch.h>

#include <cmath>

#include "core/engine/svbrdf_maps.h"

namespace mg::bench {

double Rmse(const torch::Tensor& a, const torch::Tensor& b) {
  torch::NoGradGuard no_grad;
  return std::sqrt((a.to(torch::kFloat64) - b.to(torch::kFloat64))
                       .pow(2)
                       .mean()
                       .item<double>());
}

double Ssim(const torch::Tensor& a, const torch::Tensor& b) {
  torch::NoGradGuard no_grad;
  auto x = a.to(torch::kFloat32).cpu();
  auto y = b.to(torch::kFloat32).cpu();
  const int64_t n = x.size(0), c = x.size(1);
  const int64_t k = std::min<int64_t>(11, x.size(-1));
  auto g = torch::arange(k, torch::kFloat32) - (k - 1) / 2.0;
  g = torch::exp(-g.pow(2) / (2 * 1.5 * 1.5));
  g = (g / g.sum()).view({1, 1, 1, k});
  // Separable Gaussian over every channel as its own image: [N*C,1,H,W].
  auto blur = [&](const torch::Tensor& t) {
    auto u = t.reshape({n * c, 1, t.size(-2), t.size(-1)});
    u = torch::conv2d(u, g);
    return torch::conv2d(u, g.transpose(2, 3));
  };
  const double c1 = 1e-4, c2 = 9e-4;
  auto mx = blur(x), my = blur(y);
  auto sxx = blur(x * x) - mx * mx;
  auto syy = blur(y * y) - my * my;
  auto sxy = blur(x * y) - mx * my;
  auto ssim = ((2 * mx * my + c1) * (2 * sxy + c2)) /
              ((mx * mx + my * my + c1) * (sxx + syy + c2));
  return ssim.to(torch::kFloat64).mean().item<double>();
}

std::map<std::string, double> MapRmse(const torch::Tensor& maps,
                                      const torch::Tensor& truth) {
  torch::NoGradGuard no_grad;
  auto t = truth.to(torch::kFloat32).cpu();
  auto m = maps.to(torch::kFloat32).cpu();
  if (t.size(-1) != m.size(-1)) {
    namespace F = torch::nn::functional;
    t = F::interpolate(t,
                       F::InterpolateFuncOptions()
                           .size(std::vector<int64_t>{m.size(-2), m.size(-1)})
                           .mode(torch::kArea));
  }
  auto part = [&](int64_t first, int64_t n) {
    return Rmse(m.narrow(1, first, n), t.narrow(1, first, n));
  };
  return {{"diffuse", part(channels::kDiffuse, 3)},
          {"normal", part(channels::kNormal, 2)},
          {"roughness", part(channels::kRoughness, 1)},
          {"specular", part(channels::kSpecular, 3)},
          {"all", Rmse(m, t)}};
}

bool AllFinite(const torch::Tensor& t) {
  return !t.defined() || torch::isfinite(t).all().item<bool>();
}

}  // namespace mg::bench
