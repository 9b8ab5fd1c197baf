// The image-based-lighting renderer against brute-force Monte Carlo
// (tests/render/ibl_reference.h): white furnace (uniform maps, constant
// environment), a non-constant environment, and its point light against
// the flash renderer.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdio>
#include <vector>

#include "core/engine/environment_map.h"
#include "core/engine/environment_shading.h"
#include "core/engine/flash_renderer.h"
#include "core/engine/ibl_renderer.h"
#include "core/engine/studio_environment.h"
#include "tests/render/ibl_reference.h"
#include "tests/render/render_test_util.h"

namespace mg {
namespace {

using testing::ReferenceRadiance;
using testing::ShadingCase;

constexpr int kSamples = 64;     // the renderer's default
constexpr int64_t kGrid = 512;  // reference: 512^2 stratified samples

// Shading cases over roughness, specular level, view angle and a tilted
// normal (the view stays in the normal's hemisphere).
std::vector<ShadingCase> Cases() {
  std::vector<ShadingCase> cases;
  const double views[][3] = {{0, 0, 1}, {0, -0.7, 0.7}, {0.9, 0.2, 0.35}};
  const double normals[][3] = {{0, 0, 1}, {0.25, -0.15, 0.95}};
  for (double r : {0.25, 0.5, 0.9}) {
    for (double s : {0.04, 0.6}) {
      for (const auto& v : views) {
        for (const auto& n : normals) {
          cases.push_back({{n[0], n[1], n[2]},
                           {v[0], v[1], v[2]},
                           {0.5, 0.3, 0.1},
                           {s, s * 0.9, s * 0.8},
                           r});
        }
      }
    }
  }
  return cases;
}

SurfacePoints PointsOf(const ShadingCase& c) {
  auto vec = [](const double v[3]) { return testing::Unit(v).view({3, 1}); };
  SurfacePoints p;
  p.normal = vec(c.normal);
  p.view = vec(c.view);
  p.position = torch::zeros({3, 1}, torch::kFloat64);
  p.diffuse =
      torch::tensor({c.diffuse[0], c.diffuse[1], c.diffuse[2]}, torch::kFloat64)
          .view({3, 1});
  p.specular = torch::tensor({c.specular[0], c.specular[1], c.specular[2]},
                             torch::kFloat64)
                   .view({3, 1});
  p.roughness = torch::full({1, 1}, c.roughness, torch::kFloat64);
  return p;
}

// Largest relative error (per channel) of the renderer over Cases().
double WorstRelativeError(const torch::Tensor& radiance) {
  auto env = EnvironmentMap::FromRadiance(radiance, torch::kFloat64);
  EXPECT_TRUE(env.ok()) << env.status().ToString();
  double worst = 0;
  for (const ShadingCase& c : Cases()) {
    auto got = ShadeEnvironment(*env, PointsOf(c), kSamples).view({3});
    auto want = ReferenceRadiance(radiance, c, kGrid);
    const double err = ((got - want).abs() / want).max().item<double>();
    EXPECT_TRUE(torch::isfinite(got).all().item<bool>());
    if (err > worst) {
      worst = err;
      std::printf(
          "  %.2f %% at r %.2f, F0 %.2f, n (%.2f %.2f %.2f), "
          "v (%.2f %.2f %.2f)\n",
          100 * err, c.roughness, c.specular[0], c.normal[0], c.normal[1],
          c.normal[2], c.view[0], c.view[1], c.view[2]);
    }
  }
  return worst;
}

TEST(IblRenderer, WhiteFurnaceMatchesMonteCarloWithin2Percent) {
  auto radiance = torch::tensor({1.0, 0.7, 0.4}, torch::kFloat64)
                      .view({3, 1, 1})
                      .expand({3, 32, 64})
                      .contiguous();
  const double worst = WorstRelativeError(radiance);
  std::printf("white furnace: worst relative error %.3f %%\n", 100 * worst);
  EXPECT_LT(worst, 0.02);
}

TEST(IblRenderer, StudioEnvironmentNearMonteCarlo) {
  const double worst =
      WorstRelativeError(StudioEnvironment(128).to(torch::kFloat64));
  std::printf("studio environment: worst relative error %.3f %%\n",
              100 * worst);
  EXPECT_LT(worst, 0.05);
}

TEST(IblRenderer, FullFrameWhiteFurnace) {
  // Uniform maps on the square under a constant environment: every pixel
  // on the square is the integral for its own view direction.
  auto radiance = torch::ones({3, 16, 32}, torch::kFloat64);
  auto env = EnvironmentMap::FromRadiance(radiance, torch::kFloat64);
  ASSERT_TRUE(env.ok());
  IblOptions o;
  o.resolution = 32;
  o.tilt_deg = 50;
  const IblRenderer renderer(&*env, o, torch::kFloat64);
  const double r = 0.5, s = 0.3, d = 0.4;
  using testing::EncodeGamma;
  auto maps = testing::ConstantMaps(
      {EncodeGamma(d), EncodeGamma(d), EncodeGamma(d), 0, 0, EncodeGamma(r),
       EncodeGamma(s), EncodeGamma(s), EncodeGamma(s)},
      8);
  auto image = renderer.RenderLinear(maps, 17);
  auto rays = renderer.camera().Rays(o.resolution);
  for (auto [i, j] :
       {std::pair{16, 16}, std::pair{11, 16}, std::pair{20, 12}}) {
    // The view direction of pixel (i, j) is minus its ray.
    auto ray = rays.index({torch::indexing::Slice(), i, j});
    ShadingCase c{{0, 0, 1},
                  {-ray[0].item<double>(), -ray[1].item<double>(),
                   -ray[2].item<double>()},
                  {d, d, d},
                  {s, s, s},
                  r};
    auto want = ReferenceRadiance(radiance, c, 512);
    auto got = image.index({torch::indexing::Slice(), i, j});
    EXPECT_LT(((got - want).abs() / want).max().item<double>(), 0.02)
        << "pixel " << i << "," << j;
  }
  // Outside the square: the background.
  EXPECT_DOUBLE_EQ(image[0][0][0].item<double>(), o.background);
}

TEST(IblRenderer, PointLightMatchesFlashRenderer) {
  // Camera straight above with the frame exactly the square: the pixel
  // centres are the flash renderer's, so the two must agree with textured
  // maps when the environment is black.
  const int64_t res = 16;
  IblOptions o;
  o.resolution = res;
  o.map_size_cm = 6.0;
  o.tilt_deg = 0;
  o.fov_deg = 40;
  o.distance_cm = 3.0 / std::tan(20 * M_PI / 180);
  o.point_light = true;
  o.light = {{1.5, -2.0, 9.0}, {1500, 1200, 900}};
  auto env =
      EnvironmentMap::FromRadiance(torch::zeros({3, 8, 16}), torch::kFloat64);
  ASSERT_TRUE(env.ok());
  const IblRenderer ibl(&*env, o, torch::kFloat64);
  auto gen = at::make_generator<at::CPUGeneratorImpl>(5);
  auto maps = (torch::rand({1, 9, res, res}, gen, torch::kFloat64) * 1.6 - 0.8);
  auto lighting = testing::MakeLighting({{0, 0, o.distance_cm}},
                                        {{1.5, -2.0, 9.0}}, 1500, 6.0);
  lighting.light_power =
      torch::tensor({1500.0, 1200.0, 900.0}, torch::kFloat64);
  const FlashRenderer flash(lighting, res, torch::kFloat64);
  auto want = flash.RenderLinear(maps)[0][0];  // [3,R,R]
  auto got = ibl.RenderLinear(maps, 0);
  EXPECT_LT(
      ((got - want).abs() / want.abs().clamp_min(1e-3)).max().item<double>(),
      1e-6);
}

}  // namespace
}  // namespace mg
