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
  auto x = a.to(torch::kFloat64).cpu();
  auto y = b.to(torch::kFloat64).cpu();
  const int64_t c = x.size(1);
  const int64_t k = std::min<int64_t>(11, x.size(-1));
  auto g = torch::arange(k, torch::kFloat64) - (k - 1) / 2.0;
  g = torch::exp(-g.pow(2) / (2 * 1.5 * 1.5));
  g = g / g.sum();
  auto window =
      (g.view({k, 1}) * g.view({1, k})).expand({c, 1, k, k}).contiguous();
  auto blur = [&](const torch::Tensor& t) {
    const std::vector<int64_t> one = {1, 1}, none = {0, 0};
    return torch::conv2d(t, window, torch::Tensor(), one, none, one, c);
  };
  const double c1 = 1e-4, c2 = 9e-4;
  auto mx = blur(x), my = blur(y);
  auto sxx = blur(x * x) - mx * mx;
  auto syy = blur(y * y) - my * my;
  auto sxy = blur(x * y) - mx * my;
  auto ssim = ((2 * mx * my + c1) * (2 * sxy + c2)) /
              ((mx * mx + my * my + c1) * (sxx + syy + c2));
  return ssim.mean().item<double>();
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
