// float64 gradients of the renderer against central finite differences,
// for every map channel and the light power.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/engine/flash_renderer.h"
#include "tests/render/render_test_util.h"

namespace mg {
namespace {

// Two views (one collocated, one separate) high above a 4x4 patch, so every
// dot product stays positive and no clamp is active: the loss is smooth.
struct SmoothSetup {
  static constexpr int64_t kRes = 4;
  Lighting lighting = testing::MakeLighting(
      {{0.5, -0.3, 12}, {-1, 0.5, 14}}, {{0.5, -0.3, 12}, {2, 1.5, 11}}, 60, 3);
  torch::Tensor maps;     // [1,9,4,4]
  torch::Tensor weights;  // [1,2,3,4,4]

  SmoothSetup() {
    auto gen = at::make_generator<at::CPUGeneratorImpl>(7);
    maps = torch::empty({1, 9, kRes, kRes}, torch::kFloat64)
               .uniform_(-0.7, 0.7, gen);
    maps.narrow(1, 3, 2).mul_(0.4);  // normals within ~25 degrees of +z
    // Rough enough and dim enough that the highlight stays below the
    // output clamp at 1: r in [0.33, 0.87], specular albedo in [0.02, 0.1].
    maps.narrow(1, 5, 1).uniform_(0.2, 0.9, gen);
    maps.narrow(1, 6, 3).uniform_(-0.9, -0.3, gen);
    weights = torch::empty({1, 2, 3, kRes, kRes}, torch::kFloat64)
                  .uniform_(-1, 1, gen);
  }

  double Loss(const FlashRenderer& r, const torch::Tensor& m,
              const torch::Tensor& power) const {
    return (r.Render(m, power) * weights).sum().item<double>();
  }
};

TEST(RendererGradients, MatchFiniteDifferencesForEveryInput) {
  SmoothSetup s;
  const FlashRenderer renderer(s.lighting, SmoothSetup::kRes, torch::kFloat64);
  const auto linear = renderer.RenderLinear(s.maps);
  ASSERT_GT(linear.min().item<double>(), 1e-4) << "output clamp would bind";
  ASSERT_LT(linear.max().item<double>(), 0.95) << "output clamp would bind";

  auto maps = s.maps.clone().requires_grad_(true);
  auto power = s.lighting.light_power.clone().requires_grad_(true);
  (renderer.Render(maps, power) * s.weights).sum().backward();
  const auto grad_maps = maps.grad();
  const auto grad_power = power.grad();

  const double eps = 1e-6;
  auto flat = s.maps.clone().view(-1);
  for (int64_t i = 0; i < flat.numel(); ++i) {
    const double saved = flat[i].item<double>();
    flat[i] = saved + eps;
    const double up = s.Loss(renderer, flat.view_as(s.maps), power.detach());
    flat[i] = saved - eps;
    const double down = s.Loss(renderer, flat.view_as(s.maps), power.detach());
    flat[i] = saved;
    const double fd = (up - down) / (2 * eps);
    const double ad = grad_maps.view(-1)[i].item<double>();
    EXPECT_NEAR(ad, fd, 1e-6 * (1 + std::abs(fd)))
        << "map channel " << (i / (SmoothSetup::kRes * SmoothSetup::kRes));
  }
  for (int64_t c = 0; c < 3; ++c) {
    auto p = s.lighting.light_power.clone();
    p[c] += eps * 100;
    const double up = s.Loss(renderer, s.maps, p);
    p[c] -= eps * 200;
    const double down = s.Loss(renderer, s.maps, p);
    const double fd = (up - down) / (2 * eps * 100);
    EXPECT_NEAR(grad_power[c].item<double>(), fd, 1e-6 * (1 + std::abs(fd)))
        << "light power channel " << c;
  }
  // Every channel matters somewhere (a zero gradient would pass trivially).
  for (int64_t ch = 0; ch < 9; ++ch) {
    EXPECT_GT(grad_maps[0][ch].abs().max().item<double>(), 1e-6)
        << "channel " << ch;
  }
}

}  // namespace
}  // namespace mg
