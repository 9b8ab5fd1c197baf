// Each StyleGAN2 operation against a direct transcription of the formulas
// of docs/model-format.md §2 (explicit loops / per-sample weights, float64).
#include "core/engine/stylegan2/ops.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "tests/generator/fixtures.h"

namespace mg::stylegan2 {
namespace {

using ::mg::testing::RelativeError;
const auto kF64 = torch::kFloat64;

torch::Tensor BlurKernel() {
  torch::Tensor k = torch::tensor({1.0, 3.0, 3.0, 1.0}, kF64);
  return (torch::outer(k, k) / 16.0).view({1, 1, 4, 4});
}

// W2[b] = W * gain * s[b] (* d[b] when demodulating), HWIO, per §2.5.
torch::Tensor PerSampleWeights(const torch::Tensor& hwio,
                               const torch::Tensor& s, bool demodulate) {
  const double gain =
      1.0 / std::sqrt(double(hwio.size(0) * hwio.size(1) * hwio.size(2)));
  // [B,kh,kw,Cin,Cout]
  torch::Tensor w1 =
      hwio.unsqueeze(0) * gain * s.view({s.size(0), 1, 1, -1, 1});
  if (!demodulate) return w1;
  torch::Tensor d = torch::rsqrt(w1.square().sum({1, 2, 3}, true) + 1e-8);
  return w1 * d;
}

struct Case {
  torch::Tensor hwio, s, x;
};

Case MakeCase(int64_t batch, int64_t cin, int64_t cout, int64_t h) {
  torch::manual_seed(11);
  return {torch::randn({3, 3, cin, cout}, kF64),
          1.0 + 0.5 * torch::randn({batch, cin}, kF64),
          torch::randn({batch, cin, h, h}, kF64)};
}

TEST(OpsTest, StylesAddOneAtRunTime) {
  torch::Tensor w = torch::randn({2, 8}, kF64);
  torch::Tensor a = torch::randn({5, 8}, kF64), b = torch::randn({5}, kF64);
  torch::Tensor expected = torch::mm(w, a.t()) / std::sqrt(8.0) + b + 1.0;
  EXPECT_LT(RelativeError(Styles(w, a, b), expected), 1e-12);
}

TEST(OpsTest, ModulatedConvEqualsPerSampleDemodulatedWeights) {
  Case c = MakeCase(2, 4, 5, 6);
  torch::Tensor gained = c.hwio / std::sqrt(4.0 * 9.0);
  torch::Tensor oihw = gained.permute({3, 2, 0, 1}).contiguous();
  torch::Tensor wsq = gained.square().sum(std::vector<int64_t>{0, 1}).t();
  torch::Tensor y = ModulatedConv3x3(c.x, c.s, oihw, wsq);
  torch::Tensor w2 = PerSampleWeights(c.hwio, c.s, true);
  for (int64_t b = 0; b < 2; ++b) {
    // y[o,p,q] = sum W2[kh,kw,i,o] x[i,p+kh-1,q+kw-1]: a cross-correlation.
    torch::Tensor ref = torch::conv2d(c.x.slice(0, b, b + 1),
                                      w2[b].permute({3, 2, 0, 1}), {}, 1, 1);
    EXPECT_LT(RelativeError(y.slice(0, b, b + 1), ref), 1e-12) << b;
  }
  // Demodulated outputs have unit-norm filters: for x = delta at the centre
  // of a 5x5 zero image, the 3x3 output neighbourhood is the filter itself.
  torch::Tensor delta = torch::zeros({1, 4, 5, 5}, kF64);
  delta.index_put_({0, 1, 2, 2}, 1.0);
  torch::Tensor r = ModulatedConv3x3(delta, c.s.slice(0, 0, 1), oihw, wsq);
  torch::Tensor taps = w2[0].select(2, 1).flip({0, 1});  // [3,3,Cout]
  EXPECT_LT(RelativeError(r[0].slice(1, 1, 4).slice(2, 1, 4).permute({1, 2, 0}),
                          taps),
            1e-12);
}

// §2.6 by explicit loops: transposed conv with flipped taps, pad 1, blur.
torch::Tensor NaiveUpConv(const torch::Tensor& x, const torch::Tensor& w2,
                          const torch::Tensor& kernel) {
  const int64_t cin = x.size(0), h = x.size(1), cout = w2.size(3);
  auto xa = x.accessor<double, 3>();
  auto wa = w2.accessor<double, 4>();
  torch::Tensor z = torch::zeros({cout, 2 * h + 3, 2 * h + 3}, kF64);  // padded
  auto za = z.accessor<double, 3>();
  for (int64_t o = 0; o < cout; ++o)
    for (int64_t i = 0; i < cin; ++i)
      for (int64_t a = 0; a < h; ++a)
        for (int64_t b = 0; b < h; ++b)
          for (int u = 0; u < 3; ++u)
            for (int v = 0; v < 3; ++v)
              za[o][1 + 2 * a + u][1 + 2 * b + v] +=
                  xa[i][a][b] * wa[2 - u][2 - v][i][o];
  auto ka = kernel.accessor<double, 4>();
  torch::Tensor y = torch::zeros({cout, 2 * h, 2 * h}, kF64);
  auto ya = y.accessor<double, 3>();
  for (int64_t o = 0; o < cout; ++o)
    for (int64_t p = 0; p < 2 * h; ++p)
      for (int64_t q = 0; q < 2 * h; ++q)
        for (int m = 0; m < 4; ++m)
          for (int n = 0; n < 4; ++n)
            ya[o][p][q] += ka[0][0][m][n] * za[o][p + m][q + n];
  return y;
}

TEST(OpsTest, UpConvWithBlurMatchesTheTransposedConvFormula) {
  Case c = MakeCase(2, 3, 4, 4);
  // An asymmetric kernel also checks it is cross-correlated, not flipped.
  torch::Tensor kernel =
      BlurKernel() + 0.01 * torch::arange(16, kF64).view({1, 1, 4, 4});
  torch::Tensor gained = c.hwio / std::sqrt(3.0 * 9.0);
  torch::Tensor phases = UpConvPhaseWeights(gained, kernel);
  ASSERT_EQ(phases.sizes().vec(), (std::vector<int64_t>{16, 3, 3, 3}));
  torch::Tensor wsq = gained.square().sum(std::vector<int64_t>{0, 1}).t();
  torch::Tensor y = ModulatedUpConv3x3(c.x, c.s, phases, wsq);
  ASSERT_EQ(y.sizes().vec(), (std::vector<int64_t>{2, 4, 8, 8}));
  torch::Tensor w2 = PerSampleWeights(c.hwio, c.s, true);
  for (int64_t b = 0; b < 2; ++b) {
    EXPECT_LT(RelativeError(y[b], NaiveUpConv(c.x[b], w2[b], kernel)), 1e-12);
  }
}

TEST(OpsTest, TransposedUpConvEqualsThePhaseForm) {
  Case c = MakeCase(2, 3, 4, 4);
  torch::Tensor kernel =
      BlurKernel() + 0.01 * torch::arange(16, kF64).view({1, 1, 4, 4});
  torch::Tensor gained = c.hwio / std::sqrt(3.0 * 9.0);
  torch::Tensor wsq = gained.square().sum(std::vector<int64_t>{0, 1}).t();
  torch::Tensor y = ModulatedUpConvTransposed3x3(
      c.x, c.s, UpConvTransposedWeights(gained), kernel, wsq);
  ASSERT_EQ(y.sizes().vec(), (std::vector<int64_t>{2, 4, 8, 8}));
  torch::Tensor w2 = PerSampleWeights(c.hwio, c.s, true);
  for (int64_t b = 0; b < 2; ++b) {
    EXPECT_LT(RelativeError(y[b], NaiveUpConv(c.x[b], w2[b], kernel)), 1e-12);
  }
  // Float32 at the channel count where the generator picks this form.
  torch::manual_seed(9);
  const auto hwio32 = torch::randn({3, 3, 512, 32}) / std::sqrt(512.0 * 9);
  const auto x32 = torch::randn({1, 512, 16, 16});
  const auto s32 = torch::randn({1, 512}) + 1;
  const auto k32 = BlurKernel().to(torch::kFloat32);
  const auto wsq32 = hwio32.square().sum(std::vector<int64_t>{0, 1}).t();
  const auto phase =
      ModulatedUpConv3x3(x32, s32, UpConvPhaseWeights(hwio32, k32), wsq32);
  const auto transposed = ModulatedUpConvTransposed3x3(
      x32, s32, UpConvTransposedWeights(hwio32), k32, wsq32);
  EXPECT_LT(RelativeError(transposed.to(kF64), phase.to(kF64)), 1e-5);
}

TEST(OpsTest, SkipUpsamplingIsZeroInsertionPad21AndFir) {
  torch::manual_seed(5);
  torch::Tensor img = torch::randn({2, 3, 4, 4}, kF64);
  torch::Tensor kernel =
      BlurKernel() + 0.01 * torch::arange(16, kF64).view({1, 1, 4, 4});
  torch::Tensor y = UpsampleSkip(img, kernel);
  ASSERT_EQ(y.sizes().vec(), (std::vector<int64_t>{2, 3, 8, 8}));
  // U[2a,2b] = img[a,b]; padded by 2 top/left, 1 bottom/right: size 11.
  torch::Tensor up = torch::zeros({2, 3, 11, 11}, kF64);
  up.slice(2, 2, 10, 2).slice(3, 2, 10, 2).copy_(img);
  torch::Tensor ref = torch::zeros({2, 3, 8, 8}, kF64);
  for (int m = 0; m < 4; ++m)
    for (int n = 0; n < 4; ++n)
      ref += kernel[0][0][m][n] * up.slice(2, m, m + 8).slice(3, n, n + 8);
  EXPECT_LT(RelativeError(y, ref), 1e-12);
  // With the public kernel (sum 4), a constant image stays constant inside.
  torch::Tensor flat =
      UpsampleSkip(torch::ones({1, 1, 4, 4}, kF64), BlurKernel());
  EXPECT_NEAR(flat[0][0][3][3].item<double>(), 1.0, 1e-12);
}

TEST(OpsTest, ToRgbIsModulatedWithoutDemodulation) {
  Case c = MakeCase(2, 4, 3, 5);
  torch::Tensor w = torch::randn({1, 1, 4, 9}, kF64);
  torch::Tensor bias = torch::randn({9}, kF64);
  torch::Tensor gained =
      (w / 2.0).permute({3, 2, 0, 1}).contiguous();  // 1/sqrt(4)
  torch::Tensor y = ModulatedToRgb(c.x, c.s, gained, bias);
  torch::Tensor w1 = PerSampleWeights(w, c.s, false);  // [B,1,1,Cin,9]
  torch::Tensor ref =
      torch::einsum("bic,bihw->bchw", {w1.select(1, 0).select(1, 0), c.x}) +
      bias.view({1, 9, 1, 1});
  EXPECT_LT(RelativeError(y, ref), 1e-12);
}

TEST(OpsTest, NoiseGoesBeforeBiasAndLeakyReluWithGain) {
  torch::Tensor y = torch::tensor({-1.0, 0.5}, kF64).view({1, 2, 1, 1});
  torch::Tensor noise = torch::full({1, 1, 1, 1}, 2.0, kF64);
  torch::Tensor out = NoiseBiasActivation(y, noise, torch::tensor(0.25, kF64),
                                          torch::tensor({-0.1, 0.1}, kF64));
  // channel 0: -1 + 0.5 - 0.1 = -0.6 -> -0.12 sqrt2; channel 1: 1.1 sqrt2.
  EXPECT_NEAR(out[0][0][0][0].item<double>(), -0.12 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(out[0][1][0][0].item<double>(), 1.1 * std::sqrt(2.0), 1e-12);
}

}  // namespace
}  // namespace mg::stylegan2
