// Gradients stay finite over the whole valid domain: normals at and past
// the horizon, roughness at its clamp limits, specular 0 and 1, grazing
// light, a pixel directly under the light, black and saturated targets,
// in float32 and float64.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <vector>

#include "core/engine/flash_renderer.h"
#include "core/engine/svbrdf_maps.h"
#include "tests/render/render_test_util.h"

namespace mg {
namespace {

constexpr int64_t kRes = 5;  // odd: the centre pixel sits at the origin
constexpr double kSize = 4;

// Maps [P,9,5,5] whose 25 pixels walk through extreme value combinations.
torch::Tensor ExtremeMaps() {
  const std::vector<std::pair<double, double>> normals = {
      {0, 0},     {1, 0},  {0, 1},
      {-1, 0},    {0, -1}, {0.70710678, 0.70710678},
      {1, 1},     {-1, 1}, {0.999, 0},
      {1, 0.0001}};
  const std::vector<double> rough = {-1, 1, -0.5, 0.5, -0.3, -0.999};
  const std::vector<double> albedo = {-1, 1};
  std::vector<torch::Tensor> sets;
  int64_t combo = 0;
  for (int set = 0; set < 6; ++set) {
    auto m = torch::empty({9, kRes, kRes}, torch::kFloat64);
    for (int64_t p = 0; p < kRes * kRes; ++p, ++combo) {
      const auto& [nx, ny] = normals[combo % normals.size()];
      const double r = rough[(combo / 3) % rough.size()];
      const double d = albedo[combo % 2], s = albedo[(combo / 2) % 2];
      const double v[9] = {d, d, d, nx, ny, r, s, s, s};
      for (int c = 0; c < 9; ++c) m[c][p / kRes][p % kRes] = v[c];
    }
    sets.push_back(m);
  }
  return torch::stack(sets);
}

// Views: a flash straight above the centre pixel (close and far), grazing
// lights from the side with an overhead camera, a grazing camera.
Lighting ExtremeViews() {
  return testing::MakeLighting({{0, 0, 10},
                                {0, 0, 0.05},
                                {0, 0, 15},
                                {0, 0, 15},
                                {-60, 0, 0.01},
                                {3, 3, 20}},
                               {{0, 0, 10},
                                {0, 0, 0.05},
                                {60, 0, 0.01},
                                {0, -2, 0.001},
                                {0, 0, 12},
                                {-3, -3, 20}},
                               1500, kSize);
}

void ExpectFiniteGradients(torch::Dtype dtype, bool clamp_latent) {
  const FlashRenderer renderer(ExtremeViews(), kRes, dtype);
  for (double target_value : {0.0, 1.0}) {
    for (bool l1 : {false, true}) {
      auto maps = ExtremeMaps().to(dtype).requires_grad_(true);
      auto power = torch::full({3}, 1500.0, dtype).requires_grad_(true);
      const auto input =
          clamp_latent ? ClampEncodedMaps(maps, RoughnessClamp::kLatent) : maps;
      const auto out = renderer.Render(input, power);
      const auto diff = out - target_value;
      const auto loss = l1 ? diff.abs().mean() : diff.pow(2).mean();
      loss.backward();
      const std::string what = std::string(c10::toString(dtype)) + " target " +
                               std::to_string(target_value) +
                               (l1 ? " L1" : " L2");
      EXPECT_TRUE(torch::isfinite(out).all().item<bool>()) << what;
      EXPECT_TRUE(torch::isfinite(maps.grad()).all().item<bool>()) << what;
      EXPECT_TRUE(torch::isfinite(power.grad()).all().item<bool>()) << what;
      EXPECT_GT(maps.grad().abs().sum().item<double>(), 0) << what;
    }
  }
}

TEST(RendererFiniteSweep, Float64) {
  ExpectFiniteGradients(torch::kFloat64, false);
}
TEST(RendererFiniteSweep, Float32) {
  ExpectFiniteGradients(torch::kFloat32, false);
}
TEST(RendererFiniteSweep, Float32ThroughLatentClamp) {
  ExpectFiniteGradients(torch::kFloat32, true);
}

}  // namespace
}  // namespace mg
