// The whole generator against the independent numpy float64 reference
// (tests/fixtures/reference_forward.py), plus batching, frozen weights and
// the noise list -> layer contract.
#include "core/engine/stylegan2/generator.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdlib>

#include "core/engine/model.h"
#include "core/engine/stylegan2/random_weights.h"
#include "core/engine/torch_file/torch_file.h"
#include "tests/generator/fixtures.h"

namespace mg::stylegan2 {
namespace {

using ::mg::testing::FreshDir;
using ::mg::testing::GetFixtures;
using ::mg::testing::Python;
using ::mg::testing::ReadFloat64;
using ::mg::testing::RelativeError;

std::string Reference() {
  return std::string(MG_SOURCE_DIR) + "/tests/fixtures/reference_forward.py";
}

std::shared_ptr<Generator> LoadGenerator(const std::string& dir) {
  auto state = torch_file::LoadStateDict(dir + "/materialgan.pth");
  EXPECT_TRUE(state.ok()) << state.status().ToString();
  auto g = Generator::FromStateDict(*state);
  // Abort the whole binary rather than dereference a missing generator.
  if (!g.ok()) {
    ADD_FAILURE() << g.status().ToString();
    std::abort();
  }
  return *g;
}

TEST(GeneratorTest, SynthesisMatchesNumpyReferenceForBothContainers) {
  const auto& f = GetFixtures();
  const std::string out = FreshDir("golden") + "/synthesis.f64";
  ASSERT_EQ(Python(Reference() + " --model " + f.zip + "/materialgan.pth" +
                   " --latent " + f.zip + "/latent_const_W+_256.pt --noise " +
                   f.zip + "/latent_const_N_256.pt --out " + out),
            0);
  const torch::Tensor golden = ReadFloat64(out, {1, 9, 32, 32});
  for (const std::string& dir : {f.zip, f.legacy}) {
    auto g = LoadGenerator(dir);
    auto wplus =
        LoadLatentFile(dir + "/latent_const_W+_256.pt", g->architecture());
    auto noise =
        LoadNoiseList(dir + "/latent_const_N_256.pt", g->architecture());
    ASSERT_TRUE(wplus.ok() && noise.ok());
    torch::NoGradGuard no_grad;
    const torch::Tensor y = g->Synthesis(*wplus, *noise);
    EXPECT_EQ(y.scalar_type(), torch::kFloat32);
    EXPECT_LT(RelativeError(y, golden), 1e-4) << dir;
    // The fixture's scaling keeps outputs mostly in [-1, 1] but not trivial.
    EXPECT_GT(golden.std().item<double>(), 0.05);
    EXPECT_LT((golden.abs() > 1).to(torch::kFloat64).mean().item<double>(),
              0.05);
  }
}

TEST(GeneratorTest, MappingTruncationAndZeroNoiseMatchNumpyReference) {
  const auto& f = GetFixtures();
  const std::string dir = FreshDir("golden_z");
  torch::manual_seed(3);
  const torch::Tensor z = torch::randn({2, 32}, torch::kFloat64);
  mg::testing::WriteFloat64(dir + "/z.f64", z);
  ASSERT_EQ(Python(Reference() + " --model " + f.zip + "/materialgan.pth --z " +
                   dir + "/z.f64 --batch 2 --out " + dir + "/y.f64 --w-out " +
                   dir + "/w.f64"),
            0);
  auto g = LoadGenerator(f.zip);
  torch::NoGradGuard no_grad;
  const torch::Tensor w = g->Mapping(z.to(torch::kFloat32));
  EXPECT_LT(RelativeError(w, ReadFloat64(dir + "/w.f64", {2, 32})), 1e-5);
  const torch::Tensor wplus = g->BroadcastAndTruncate(w);
  ASSERT_EQ(wplus.sizes().vec(), (std::vector<int64_t>{2, 8, 32}));
  const torch::Tensor y = g->Synthesis(wplus, g->ZeroNoise(1));
  EXPECT_LT(RelativeError(y, ReadFloat64(dir + "/y.f64", {2, 9, 32, 32})),
            1e-4);
}

TEST(GeneratorTest, BatchOfTwoEqualsTwoSingleRuns) {
  auto g = LoadGenerator(GetFixtures().zip);
  torch::manual_seed(1);
  const torch::Tensor wplus =
      g->MeanLatent().repeat({2, 1, 1}) + 0.3 * torch::randn({2, 8, 32});
  std::vector<torch::Tensor> noise;
  for (int r : g->architecture().noise_resolutions) {
    noise.push_back(torch::randn({2, 1, r, r}));
  }
  torch::NoGradGuard no_grad;
  const torch::Tensor both = g->Synthesis(wplus, noise);
  for (int64_t b = 0; b < 2; ++b) {
    std::vector<torch::Tensor> one;
    for (const auto& n : noise) one.push_back(n.slice(0, b, b + 1));
    const torch::Tensor single = g->Synthesis(wplus.slice(0, b, b + 1), one);
    EXPECT_LT(RelativeError(both.slice(0, b, b + 1), single), 1e-5) << b;
  }
}

TEST(GeneratorTest, GradientsReachWplusAndNoiseButNoWeight) {
  auto g = LoadGenerator(GetFixtures().zip);
  torch::Tensor wplus = g->MeanLatent().clone().requires_grad_(true);
  std::vector<torch::Tensor> noise = g->ZeroNoise(1);
  for (auto& n : noise) n.requires_grad_(true);
  g->Synthesis(wplus, noise).square().sum().backward();
  ASSERT_TRUE(wplus.grad().defined());
  EXPECT_GT(wplus.grad().abs().sum().item<double>(), 0.0);
  for (size_t i = 0; i < noise.size(); ++i) {
    ASSERT_TRUE(noise[i].grad().defined()) << i;
    EXPECT_GT(noise[i].grad().abs().sum().item<double>(), 0.0) << i;
  }
  const auto weights = g->Weights();
  EXPECT_GT(weights.size(), 40u);
  for (const auto& w : weights) {
    EXPECT_FALSE(w.requires_grad());
    EXPECT_FALSE(w.grad().defined());
  }
}

TEST(GeneratorTest, NoiseListIndexIDrivesLayerI) {
  // Zero every noise strength but layer k's: then only noise map k can
  // change the output, at the resolution of layer k.
  RandomGeneratorConfig c;
  c.resolution = 16;
  c.max_channels = 8;
  StateDict state = RandomStateDict(c);
  for (int k : {0, 3, 4}) {
    StateDict s = state;
    for (int i = 0; i < 5; ++i) {
      const std::string key =
          "synthesis.layer" + std::to_string(i) + ".noise_strength";
      s[key] = torch::tensor(i == k ? 0.5f : 0.0f);
    }
    auto g = Generator::FromStateDict(s);
    ASSERT_TRUE(g.ok());
    std::vector<torch::Tensor> noise = (*g)->ZeroNoise(1);
    for (auto& n : noise) n.requires_grad_(true);
    (*g)->Synthesis((*g)->MeanLatent(), noise).sum().backward();
    for (int i = 0; i < 5; ++i) {
      const double gsum = noise[i].grad().abs().sum().item<double>();
      if (i == k) {
        EXPECT_GT(gsum, 0.0) << "layer " << k;
      } else {
        EXPECT_EQ(gsum, 0.0) << "noise " << i << " with only layer " << k;
      }
    }
  }
}

TEST(GeneratorTest, Float64CopyAgreesWithFloat32) {
  auto g = LoadGenerator(GetFixtures().zip);
  torch::NoGradGuard no_grad;
  const torch::Tensor y32 = g->Synthesis(g->MeanLatent(), g->ZeroNoise(1));
  g->To(torch::kFloat64);
  EXPECT_EQ(g->options().dtype(), torch::kFloat64);
  const torch::Tensor y64 = g->Synthesis(g->MeanLatent(), g->ZeroNoise(1));
  EXPECT_EQ(y64.scalar_type(), torch::kFloat64);
  EXPECT_LT(RelativeError(y32, y64), 1e-5);
}

TEST(GeneratorTest, BadInputsAreReportedBeforeSynthesis) {
  auto g = LoadGenerator(GetFixtures().zip);
  const Status s = g->ValidateInputs(torch::zeros({1, 7, 32}), g->ZeroNoise(1));
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("[B, 8, 32]"), std::string::npos) << s.message();
  auto noise = g->ZeroNoise(1);
  noise[2] = torch::zeros({1, 1, 4, 4});
  const Status n = g->ValidateInputs(g->MeanLatent(), noise);
  EXPECT_NE(n.message().find("noise map 2"), std::string::npos) << n.message();
  EXPECT_THROW(g->Synthesis(g->MeanLatent(), noise), c10::Error);
}

TEST(GeneratorTest, PublicSizedRandomGeneratorRuns) {
  RandomGeneratorConfig c;
  c.resolution = 16;  // public channel counts (512), kept quick
  auto g = Generator::FromStateDict(RandomStateDict(c));
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  torch::NoGradGuard no_grad;
  const torch::Tensor y =
      (*g)->Synthesis((*g)->MeanLatent(), (*g)->ZeroNoise(1));
  EXPECT_EQ(y.sizes().vec(), (std::vector<int64_t>{1, 9, 16, 16}));
  EXPECT_TRUE(torch::isfinite(y).all().item<bool>());
  EXPECT_LT(y.abs().max().item<double>(), 3.0);
}

}  // namespace
}  // namespace mg::stylegan2
