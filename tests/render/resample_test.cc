#include "core/engine/resample.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>

namespace mg {
namespace {

// Columns 1,0,0,0 repeated: detail at a quarter of the pixel rate.
torch::Tensor Comb(int64_t n) {
  auto row = (torch::arange(n) % 4 == 0).to(torch::kFloat32);
  return row.view({1, 1, 1, n}).expand({1, 1, n, n}).contiguous();
}

TEST(Resample, AreaAveragesTheCoveredPixels) {
  auto img = torch::rand({2, 3, 16, 16});
  auto out = ResampleImages(img, 4);
  auto expected = img.view({2, 3, 4, 4, 4, 4}).mean({3, 5});
  EXPECT_TRUE(torch::allclose(out, expected, 1e-6, 1e-6));
  // Detail finer than the output pitch averages out: no aliasing.
  auto comb = ResampleImages(Comb(16), 4, ResampleFilter::kArea);
  EXPECT_TRUE(torch::allclose(comb, torch::full_like(comb, 0.25), 1e-6, 1e-6));
}

TEST(Resample, Lanczos4ShrinksWithoutAntialiasingAsThePublicCode) {
  // OpenCV's Lanczos-4 keeps its 8 taps at the source pitch: shrinking the
  // comb 4x samples between its teeth (0 after the negative lobe clamps),
  // where the area filter gives the true mean 0.25.
  auto comb = ResampleImages(Comb(16), 4, ResampleFilter::kLanczos4Uint8);
  EXPECT_LT(comb.max().item<double>(), 0.05);
}

// Lanczos-4 weight of a tap at distance d.
double L4(double d) {
  if (std::abs(d) < 1e-12) return 1;
  const double p = M_PI * d;
  return 4 * std::sin(p) * std::sin(p / 4) / (p * p);
}

int Reflect101(int i, int n) {
  if (i < 0) return -i;
  if (i >= n) return 2 * (n - 1) - i;
  return i;
}

TEST(Resample, Lanczos4MatchesTheFormulaOnEightBitValues) {
  // A non-constant 8-bit image, enlarged 6 -> 9 (a fractional pitch).
  const int n = 6, m = 9;
  auto img = (torch::randint(0, 256, {1, 1, n, n}) / 255.0).to(torch::kFloat32);
  auto out = ResampleImages(img, m, ResampleFilter::kLanczos4Uint8);
  auto src = (img.to(torch::kFloat64) * 255).round();
  double worst = 0;
  for (int y = 0; y < m; ++y) {
    for (int x = 0; x < m; ++x) {
      const double fy = (y + 0.5) * n / m - 0.5, fx = (x + 0.5) * n / m - 0.5;
      const int sy = static_cast<int>(std::floor(fy)),
                sx = static_cast<int>(std::floor(fx));
      double acc = 0, wsum = 0;
      for (int i = -3; i <= 4; ++i) {
        for (int j = -3; j <= 4; ++j) {
          const double w = L4(fy - (sy + i)) * L4(fx - (sx + j));
          acc += w * src[0][0][Reflect101(sy + i, n)][Reflect101(sx + j, n)]
                         .item<double>();
          wsum += w;
        }
      }
      const double expected = std::clamp(std::round(acc / wsum), 0.0, 255.0);
      worst = std::max(
          worst, std::abs(out[0][0][y][x].item<double>() * 255 - expected));
    }
  }
  EXPECT_LE(worst, 1.0 + 1e-4);  // within one 8-bit level (rounding ties)
  EXPECT_FALSE(torch::allclose(
      out, ResampleImages(img, m, ResampleFilter::kArea), 1e-3, 1e-3));
}

TEST(Resample, TheSameSizeIsReturnedUnchanged) {
  auto img = torch::rand({1, 3, 8, 8});
  EXPECT_TRUE(
      ResampleImages(img, 8, ResampleFilter::kLanczos4Uint8).equal(img));
  EXPECT_TRUE(ResampleImages(img, 8).equal(img));
}

}  // namespace
}  // namespace mg
