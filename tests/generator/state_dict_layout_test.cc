// Architecture inference and key/shape validation of materialgan.pth.
#include "core/engine/stylegan2/state_dict_layout.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/engine/stylegan2/random_weights.h"
#include "core/engine/torch_file/torch_file.h"
#include "tests/generator/fixtures.h"

namespace mg::stylegan2 {
namespace {

using ::testing::HasSubstr;

TEST(StateDictLayoutTest, PublicConfigurationMatchesTheFactSheetTotals) {
  const Architecture arch = RandomArchitecture({});
  const auto specs = ExpectedLayout(arch);
  EXPECT_EQ(specs.size(), 131u);  // 132 live keys minus truncation.truncation
  int64_t params = 0, buffers = 0;
  for (const auto& s : specs) {
    int64_t n = 1;
    for (int64_t d : s.shape) n *= d;
    (s.parameter ? params : buffers) += n;
  }
  EXPECT_EQ(params, 30052044);  // docs/model-format.md §1.1
  EXPECT_EQ(buffers, 175360);   // w_avg 512 + noises 174736 + 7 kernels x 16
}

TEST(StateDictLayoutTest, InfersThePublicArchitectureFromShapes) {
  auto arch = InferArchitecture(RandomStateDict({}));
  ASSERT_TRUE(arch.ok()) << arch.status().ToString();
  EXPECT_EQ(arch->resolution, 256);
  EXPECT_EQ(arch->num_ws, 14);
  EXPECT_EQ(arch->w_dim, 512);
  EXPECT_EQ(arch->z_dim, 512);
  EXPECT_EQ(arch->image_channels, 9);
  EXPECT_EQ(arch->mapping_layers, 8);
  EXPECT_EQ(arch->block_channels,
            (std::vector<int>{512, 512, 512, 512, 512, 256, 128}));
  EXPECT_EQ(
      arch->noise_resolutions,
      (std::vector<int>{4, 8, 8, 16, 16, 32, 32, 64, 64, 128, 128, 256, 256}));
  EXPECT_EQ(arch->parameter_count, 30052044);
}

TEST(StateDictLayoutTest, InfersReducedConfigurationsFromTheFixture) {
  auto state = torch_file::LoadStateDict(mg::testing::GetFixtures().zip +
                                         "/materialgan.pth");
  ASSERT_TRUE(state.ok()) << state.status().ToString();
  auto arch = InferArchitecture(*state);
  ASSERT_TRUE(arch.ok());
  EXPECT_EQ(arch->resolution, 32);
  EXPECT_EQ(arch->block_channels, (std::vector<int>{32, 32, 32, 16}));
  EXPECT_EQ(arch->w_dim, 32);
  EXPECT_EQ(arch->num_ws, 8);
  EXPECT_TRUE(ValidateStateDict(*state, *arch).ok());
}

class ValidationErrorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    RandomGeneratorConfig c;
    c.resolution = 16;
    c.max_channels = 8;
    state_ = RandomStateDict(c);
  }
  std::string Error() {
    auto g = Generator::FromStateDict(state_);
    EXPECT_FALSE(g.ok());
    return g.ok() ? "" : g.status().message();
  }
  StateDict state_;
};

TEST_F(ValidationErrorTest, MissingKeyNamesKeyAndExpectedShape) {
  state_.erase("synthesis.layer2.style.bias");
  EXPECT_THAT(Error(), HasSubstr("missing key 'synthesis.layer2.style.bias' "
                                 "(expected shape [8])"));
}

TEST_F(ValidationErrorTest, ExtraKeyIsNamedWithItsShape) {
  state_["synthesis.layer2.extra"] = torch::zeros({2, 3});
  EXPECT_THAT(
      Error(),
      HasSubstr("unexpected key 'synthesis.layer2.extra' (shape [2, 3])"));
}

TEST_F(ValidationErrorTest, MisshapedKeyNamesActualAndExpectedShapes) {
  // A PyTorch-layout (OIHW) weight where the TF HWIO one belongs: the
  // majority vote still infers 8 channels, so the error is about this key.
  state_["synthesis.layer3.weight"] = torch::zeros({8, 8, 3, 5});
  EXPECT_THAT(Error(), HasSubstr("key 'synthesis.layer3.weight' has shape "
                                 "[8, 8, 3, 5], expected [3, 3, 8, 8]"));
}

TEST_F(ValidationErrorTest, NonFloatAndNonFiniteValuesAreErrors) {
  state_["synthesis.layer0.bias"] = torch::zeros({8}, torch::kInt64);
  EXPECT_THAT(Error(), HasSubstr("'synthesis.layer0.bias' has dtype Long"));
  state_["synthesis.layer0.bias"] = torch::full({8}, NAN);
  EXPECT_THAT(Error(), HasSubstr("'synthesis.layer0.bias' contains NaN"));
}

TEST_F(ValidationErrorTest, TruncationBufferIsAcceptedWhenPresent) {
  state_["truncation.truncation"] = torch::ones({1, 6, 1});
  EXPECT_TRUE(Generator::FromStateDict(state_).ok());
}

TEST(StateDictLayoutTest, ForeignStateDictIsNotAGenerator) {
  StateDict vgg = {{"features.0.weight", torch::zeros({64, 3, 3, 3})}};
  auto g = Generator::FromStateDict(vgg);
  ASSERT_FALSE(g.ok());
  EXPECT_THAT(g.status().message(), HasSubstr("not a StyleGAN2 generator"));
}

}  // namespace
}  // namespace mg::stylegan2
