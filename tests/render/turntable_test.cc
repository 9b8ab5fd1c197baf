// The turntable turns the material, textured normals included, against a
// reference that does not go through the renderer's rotation: a square
// turned 90 degrees counter-clockwise (seen from the camera) shows what the
// unturned square shows with its maps turned by torch::rot90 and their
// normals' xy turned by 90 degrees (core/engine/ibl_renderer_->cc: texture
// columns along x, rows from the top).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <memory>
#include <vector>

#include "core/engine/environment_map.h"
#include "core/engine/flash_renderer.h"
#include "core/engine/ibl_renderer.h"
#include "core/engine/studio_environment.h"
#include "core/engine/svbrdf_maps.h"
#include "core/io/relit_preview.h"

namespace mg {
namespace {

// Random encoded maps with strongly tilted, textured normals.
torch::Tensor TexturedMaps(int64_t side) {
  auto gen = at::make_generator<at::CPUGeneratorImpl>(5);
  auto maps = torch::rand({1, channels::kCount, side, side}, gen) * 1.6 - 0.8;
  maps.narrow(1, channels::kNormal, 2).mul_(1.2);  // tilts up to ~60 degrees
  return maps;
}

// `maps` turned 90 degrees counter-clockwise: texels by rot90, and each
// normal (x, y) -> (-y, x).
torch::Tensor TurnedQuarter(const torch::Tensor& maps) {
  auto turned = torch::rot90(maps, 1, {2, 3}).clone();
  const auto nx = maps.select(1, channels::kNormal);
  const auto ny = maps.select(1, channels::kNormal + 1);
  turned.select(1, channels::kNormal).copy_(torch::rot90(-ny, 1, {1, 2}));
  turned.select(1, channels::kNormal + 1).copy_(torch::rot90(nx, 1, {1, 2}));
  return turned;
}

// Fraction of pixels where the images differ by more than `tolerance`.
double DifferingFraction(const torch::Tensor& a, const torch::Tensor& b,
                         double tolerance) {
  return ((a - b).abs().amax(0) > tolerance)
      .to(torch::kFloat64)
      .mean()
      .item<double>();
}

// 64^2 frames of the built-in studio.
class Turntable : public ::testing::Test {
 protected:
  void SetUp() override {
    auto env =
        EnvironmentMap::FromRadiance(StudioEnvironment(), torch::kFloat32);
    ASSERT_TRUE(env.ok()) << env.status().ToString();
    env_ = std::make_unique<EnvironmentMap>(std::move(*env));
    IblOptions frame;
    frame.resolution = 64;
    frame.samples = 16;
    renderer_ = std::make_unique<IblRenderer>(env_.get(), frame);
  }

  torch::NoGradGuard no_grad_;
  std::unique_ptr<EnvironmentMap> env_;
  std::unique_ptr<IblRenderer> renderer_;
};

TEST_F(Turntable, AQuarterTurnShowsTheTurnedMapsNormalsIncluded) {
  const torch::Tensor maps = TexturedMaps(32);
  const std::vector<torch::Tensor> frames =
      RenderTurntable(*renderer_, maps, 4);
  ASSERT_EQ(frames.size(), 4u);
  const torch::Tensor reference =
      GammaEncode(renderer_->RenderLinear(TurnedQuarter(maps), 0));
  // Pixels on the square's edge may fall either side of it.
  EXPECT_LT(DifferingFraction(frames[1], reference, 1e-3), 0.03);
  EXPECT_LT((frames[1] - reference).abs().mean().item<double>(), 2e-4);

  // What it rules out: the texture turned but not its normals, and the
  // turn the other way round.
  auto texels_only = torch::rot90(maps, 1, {2, 3}).clone();
  const torch::Tensor wrong_normals =
      GammaEncode(renderer_->RenderLinear(texels_only, 0));
  EXPECT_GT(DifferingFraction(frames[1], wrong_normals, 1e-3), 0.3);
  EXPECT_GT(DifferingFraction(frames[3], reference, 1e-3), 0.3);
}

TEST_F(Turntable, FrameKIsTheStillAtKTurnsOfThreeSixtyOverN) {
  const torch::Tensor maps = TexturedMaps(32);
  const int n = 6;
  const std::vector<torch::Tensor> frames =
      RenderTurntable(*renderer_, maps, n);
  ASSERT_EQ(frames.size(), static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) {
    SCOPED_TRACE(k);
    const torch::Tensor still =
        GammaEncode(renderer_->RenderLinear(maps, 360.0 * k / n));
    EXPECT_LT((frames[k] - still).abs().max().item<double>(), 1e-5);
    if (k > 0) {  // and it has turned
      EXPECT_GT(DifferingFraction(frames[k], frames[0], 1e-3), 0.3);
    }
  }
}

}  // namespace
}  // namespace mg
