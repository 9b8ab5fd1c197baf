// A generator with the real model's 512 channels at 64^2 against the numpy
// reference: its up-convs into 32^2 and 64^2 read 512 channels, so they take
// the transposed conv + blur form (core/engine/stylegan2/generator.cc), the
// path of the 256^2 model, which the narrow fixtures never reach.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <vector>

#include "core/engine/model.h"
#include "core/engine/stylegan2/generator.h"
#include "core/engine/torch_file/torch_file.h"
#include "tests/generator/fixtures.h"

namespace mg::stylegan2 {
namespace {

using ::mg::testing::FreshDir;
using ::mg::testing::Python;
using ::mg::testing::ReadFloat64;
using ::mg::testing::RelativeError;

std::string Fixture(const std::string& name) {
  return std::string(MG_SOURCE_DIR) + "/tests/fixtures/" + name;
}

TEST(WideGeneratorTest, TransposedUpConvsMatchNumpyReferenceAt64) {
  const std::string dir = FreshDir("wide");
  // fmaps_base 16384: 512 channels at 4..32^2, 256 at 64^2.
  ASSERT_EQ(Python(Fixture("make_tiny_model.py") + " --out " + dir +
                   " --resolution 64 --max-channels 512 --fmaps-base 16384"
                   " --mapping-layers 2 --seed 11"),
            0);
  ASSERT_EQ(Python(Fixture("reference_forward.py") + " --model " + dir +
                   "/materialgan.pth --latent " + dir +
                   "/latent_const_W+_256.pt --noise " + dir +
                   "/latent_const_N_256.pt --out " + dir + "/y.f64"),
            0);
  auto state = torch_file::LoadStateDict(dir + "/materialgan.pth");
  ASSERT_TRUE(state.ok()) << state.status().ToString();
  auto g = Generator::FromStateDict(*state);
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  const Architecture& a = (*g)->architecture();
  ASSERT_EQ(a.block_channels, (std::vector<int>{512, 512, 512, 512, 256}));
  auto wplus = LoadLatentFile(dir + "/latent_const_W+_256.pt", a);
  auto noise = LoadNoiseList(dir + "/latent_const_N_256.pt", a);
  ASSERT_TRUE(wplus.ok() && noise.ok());
  const torch::Tensor golden = ReadFloat64(dir + "/y.f64", {1, 9, 64, 64});
  torch::NoGradGuard no_grad;
  const torch::Tensor y = (*g)->Synthesis(*wplus, *noise);
  EXPECT_LT(RelativeError(y, golden), 1e-4);
  EXPECT_GT(golden.std().item<double>(), 0.05);  // not a trivial output
  // Fine detail comes from the 64^2 layers: compare it alone too, so an
  // error confined to the last up-conv cannot hide under the coarse signal.
  namespace F = torch::nn::functional;
  auto detail = [](const torch::Tensor& t) {
    auto t64 = t.to(torch::kFloat64);
    return t64 - F::interpolate(F::avg_pool2d(t64, F::AvgPool2dFuncOptions(2)),
                                F::InterpolateFuncOptions()
                                    .scale_factor(std::vector<double>{2, 2})
                                    .mode(torch::kNearest));
  };
  EXPECT_LT(RelativeError(detail(y), detail(golden)), 1e-3);
  EXPECT_GT(detail(golden).std().item<double>(), 1e-3);
}

}  // namespace
}  // namespace mg::stylegan2
