// ClampEncodedMaps (core/engine/svbrdf_maps.h) against the clamps written
// out channel by channel, as the reference's latent_to_textures and its
// older version apply them: diffuse 0-2, normal 3-4, roughness 5, specular
// 6-8, every channel to [-1, 1] but roughness.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/engine/svbrdf_maps.h"

namespace mg {
namespace {

torch::Tensor WrittenOut(const torch::Tensor& maps, double rough_lo,
                         double rough_hi) {
  torch::Tensor out = maps.clamp(-1, 1);
  out.select(1, 5).copy_(maps.select(1, 5).clamp(rough_lo, rough_hi));
  return out;
}

TEST(EncodedMapsClamp, EachModeClampsTheChannelsItNames) {
  torch::manual_seed(3);
  const torch::Tensor maps = 3 * torch::randn({2, 9, 8, 8});  // far outside
  EXPECT_TRUE(torch::equal(ClampEncodedMaps(maps, RoughnessClamp::kLatent),
                           WrittenOut(maps, -0.5, 0.5)));
  EXPECT_TRUE(torch::equal(ClampEncodedMaps(maps, RoughnessClamp::kOld),
                           WrittenOut(maps, -0.3, 1.0)));
  EXPECT_TRUE(torch::equal(ClampEncodedMaps(maps, RoughnessClamp::kFull),
                           maps.clamp(-1, 1)));
  // Values inside every range pass unchanged.
  const torch::Tensor inside = 0.2 * torch::rand({1, 9, 4, 4}) - 0.1;
  for (auto mode :
       {RoughnessClamp::kLatent, RoughnessClamp::kOld, RoughnessClamp::kFull}) {
    EXPECT_TRUE(torch::equal(ClampEncodedMaps(inside, mode), inside));
  }
}

}  // namespace
}  // namespace mg
