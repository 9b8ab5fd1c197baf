#include "core/engine/resample.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <opencv2/imgproc.hpp>
#include <string>
#include <utility>
#include <vector>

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

// [1,2,n,n] in [0,1]: a one-pixel checker (the worst case for the border
// rule) and a diagonal ramp, on 8-bit levels.
torch::Tensor CheckerAndRamp(int64_t n) {
  auto i = torch::arange(n).view({n, 1}), j = torch::arange(n).view({1, n});
  auto checker = ((i + j) % 2).to(torch::kFloat32) * 0.6 + 0.2;
  auto ramp = (i + 2 * j).to(torch::kFloat32) / (3 * (n - 1));
  return (torch::stack({checker, ramp}).unsqueeze(0) * 255).round() / 255;
}

// cv::resize with INTER_LANCZOS4 on each channel's 8-bit levels: the
// public code's own call, an implementation independent of ours.
torch::Tensor OpenCvLanczos(const torch::Tensor& images, int64_t res) {
  auto out = torch::empty({images.size(0), images.size(1), res, res});
  for (int64_t c = 0; c < images.size(1); ++c) {
    auto levels = (images[0][c] * 255).round().to(torch::kUInt8).contiguous();
    cv::Mat src(int(levels.size(0)), int(levels.size(1)), CV_8UC1,
                levels.data_ptr<uint8_t>());
    cv::Mat dst;
    cv::resize(src, dst, cv::Size(int(res), int(res)), 0, 0,
               cv::INTER_LANCZOS4);
    out[0][c].copy_(torch::from_blob(dst.data, {res, res}, torch::kUInt8)
                        .to(torch::kFloat32) /
                    255);
  }
  return out;
}

TEST(Resample, Lanczos4MatchesOpenCvUpAndDown) {
  for (auto [from, to] : std::vector<std::pair<int64_t, int64_t>>{
           {8, 20}, {20, 8}, {16, 32}, {12, 18}, {6, 9}, {32, 16}}) {
    SCOPED_TRACE(std::to_string(from) + " -> " + std::to_string(to));
    const auto images = CheckerAndRamp(from);
    const auto ours =
        ResampleImages(images, to, ResampleFilter::kLanczos4Uint8);
    const auto theirs = OpenCvLanczos(images, to);
    ASSERT_EQ(ours.sizes(), theirs.sizes());
    // OpenCV sums in fixed point: one level apart at most. A reflect-101
    // border (OpenCV's filter default, not resize's) is 10-100 levels off.
    EXPECT_LE((ours - theirs).abs().max().item<double>(), 1.0 / 255 + 1e-6);
    // The area/bicubic filter is far from it on this input, so the
    // comparison tells Lanczos from them.
    const auto other = ResampleImages(images, to, ResampleFilter::kArea);
    EXPECT_GT((other - theirs).abs().max().item<double>(), 4.0 / 255);
  }
}

TEST(Resample, TheSameSizeIsReturnedUnchanged) {
  auto img = torch::rand({1, 3, 8, 8});
  EXPECT_TRUE(
      ResampleImages(img, 8, ResampleFilter::kLanczos4Uint8).equal(img));
  EXPECT_TRUE(ResampleImages(img, 8).equal(img));
}

}  // namespace
}  // namespace mg
