// Files written the way the public generator class writes them (z = w = 512,
// mapping hidden width = fmaps_max) at several resolutions, channel bases,
// channel caps, mapping depths and both containers: the inferred
// architecture, `mgmodel info` and `mgmodel generate --raw` against the numpy
// reference (tests/fixtures/reference_forward.py), and the mapping network.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <torch/torch.h>

#include <ostream>

#include "core/engine/model.h"
#include "core/engine/stylegan2/state_dict_layout.h"
#include "core/engine/torch_file/torch_file.h"
#include "tests/generator/fixtures.h"

namespace mg::stylegan2 {
namespace {

using ::mg::testing::FreshDir;
using ::mg::testing::Python;
using ::mg::testing::ReadBytes;
using ::mg::testing::ReadFloat64;
using ::mg::testing::RelativeError;
using ::mg::testing::Shell;

struct PublicClassCase {
  const char* name;
  int resolution;
  int fmaps_max;   // channel cap, also the mapping's hidden width
  int fmaps_base;  // 0: the class's default 32768
  int mapping_layers;
  bool legacy;                // legacy container with cuda:0 storage tags
  std::vector<int> channels;  // expected per block
};

void PrintTo(const PublicClassCase& c, std::ostream* os) { *os << c.name; }

constexpr int kPublicWDim = 512;  // the class's z_space_dim and w_space_dim

std::string Fixture(const std::string& name) {
  return std::string(MG_SOURCE_DIR) + "/tests/fixtures/" + name;
}
std::string Tool() { return std::string(MG_BINARY_DIR) + "/tools/mgmodel"; }

class PublicClassTest : public ::testing::TestWithParam<PublicClassCase> {
 protected:
  void SetUp() override {
    const PublicClassCase& c = GetParam();
    dir_ = FreshDir(c.name);
    std::string args = " --out " + dir_ + " --public-class --resolution " +
                       std::to_string(c.resolution) + " --max-channels " +
                       std::to_string(c.fmaps_max) + " --mapping-layers " +
                       std::to_string(c.mapping_layers) + " --seed 11";
    if (c.fmaps_base) args += " --fmaps-base " + std::to_string(c.fmaps_base);
    if (c.legacy) args += " --legacy --cuda-tag";
    ASSERT_EQ(Python(Fixture("make_tiny_model.py") + args), 0);
    pth_ = dir_ + "/materialgan.pth";
  }
  std::string dir_, pth_;
};

TEST_P(PublicClassTest, ArchitectureIsInferredWithItsMappingWidth) {
  const PublicClassCase& c = GetParam();
  auto state = torch_file::LoadStateDict(pth_);
  ASSERT_TRUE(state.ok()) << state.status().ToString();
  auto arch = InferArchitecture(*state);
  ASSERT_TRUE(arch.ok()) << arch.status().ToString();
  EXPECT_EQ(arch->resolution, c.resolution);
  EXPECT_EQ(arch->z_dim, kPublicWDim);
  EXPECT_EQ(arch->w_dim, kPublicWDim);
  EXPECT_EQ(arch->mapping_layers, c.mapping_layers);
  EXPECT_EQ(arch->mapping_width,
            c.mapping_layers > 1 ? c.fmaps_max : kPublicWDim);
  EXPECT_EQ(arch->block_channels, c.channels);
  EXPECT_TRUE(ValidateStateDict(*state, *arch).ok());
  EXPECT_EQ(ExpectedLayout(*arch).size(), state->size());
}

TEST_P(PublicClassTest, MappingMatchesTheReference) {
  const PublicClassCase& c = GetParam();
  torch::manual_seed(5);
  const torch::Tensor z = torch::randn({1, kPublicWDim}, torch::kFloat64);
  mg::testing::WriteFloat64(dir_ + "/z.f64", z);
  ASSERT_EQ(Python(Fixture("reference_forward.py") + " --model " + pth_ +
                   " --z " + dir_ + "/z.f64 --out " + dir_ + "/y.f64" +
                   " --w-out " + dir_ + "/w.f64"),
            0);
  auto model = LoadModel(pth_);
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  const Generator& g = *model->generator;
  torch::NoGradGuard no_grad;
  const torch::Tensor w = g.Mapping(z.to(torch::kFloat32));
  EXPECT_LT(RelativeError(w, ReadFloat64(dir_ + "/w.f64", {1, kPublicWDim})),
            1e-5);
  const torch::Tensor y =
      g.Synthesis(g.BroadcastAndTruncate(w), g.ZeroNoise(1));
  const int r = c.resolution;
  EXPECT_LT(RelativeError(y, ReadFloat64(dir_ + "/y.f64", {1, 9, r, r})), 1e-4);
}

TEST_P(PublicClassTest, MgmodelInfoAndGenerateMatchTheReference) {
  const PublicClassCase& c = GetParam();
  struct stat st {};
  ASSERT_EQ(stat(Tool().c_str(), &st), 0) << Tool() << " is not built";
  ASSERT_EQ(Shell(Tool() + " info " + pth_ + " > " + dir_ + "/info.txt"), 0);
  const std::string info = ReadBytes(dir_ + "/info.txt");
  EXPECT_NE(info.find("w_dim / z_dim    512 / 512"), std::string::npos) << info;
  if (c.mapping_layers > 1) {
    EXPECT_NE(info.find("(hidden width " + std::to_string(c.fmaps_max) + ")"),
              std::string::npos)
        << info;
  }
  const std::string latent = dir_ + "/latent_const_W+_256.pt";
  const std::string noise = dir_ + "/latent_const_N_256.pt";
  ASSERT_EQ(Shell(Tool() + " --threads 1 generate --model " + pth_ +
                  " --latent " + latent + " --noise " + noise + " --out " +
                  dir_ + "/maps --raw " + dir_ + "/raw.f32 > /dev/null"),
            0);
  ASSERT_EQ(Python(Fixture("reference_forward.py") + " --model " + pth_ +
                   " --latent " + latent + " --noise " + noise + " --out " +
                   dir_ + "/ref.f64"),
            0);
  const int r = c.resolution;
  std::string raw = ReadBytes(dir_ + "/raw.f32");
  ASSERT_EQ(raw.size(), size_t(9) * r * r * sizeof(float));
  const torch::Tensor out =
      torch::from_blob(raw.data(), {9, r, r}, torch::kFloat32).clone();
  const torch::Tensor ref = ReadFloat64(dir_ + "/ref.f64", {9, r, r});
  EXPECT_LT(RelativeError(out, ref), 1e-4);
  EXPECT_GT(ref.std().item<double>(), 0.05);  // not a trivial output
}

// channels(r) = min(fmaps_base / r, fmaps_max), r = 4, 8, ...
INSTANTIATE_TEST_SUITE_P(
    Configurations, PublicClassTest,
    ::testing::Values(
        PublicClassCase{
            "cap64_32px_zip", 32, 64, 0, 8, false, {64, 64, 64, 64}},
        PublicClassCase{"cap32_base1024_64px_legacy",
                        64,
                        32,
                        1024,
                        8,
                        true,
                        {32, 32, 32, 32, 16}},
        PublicClassCase{"cap128_base512_16px_depth2_zip",
                        16,
                        128,
                        512,
                        2,
                        false,
                        {128, 64, 32}},
        PublicClassCase{
            "cap16_8px_depth1_legacy", 8, 16, 0, 1, true, {16, 16}}),
    [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace mg::stylegan2
