#include "core/engine/resample.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace mg {

namespace {

constexpr int kLanczosTaps = 8;

// cv::resize clamps taps outside the image to the edge pixel (unlike its
// filters' reflect-101 default); tests/render/resample_test.cc checks this
// against cv::resize itself.
int64_t ClampToEdge(int64_t i, int64_t n) {
  return std::min<int64_t>(std::max<int64_t>(i, 0), n - 1);
}

// [dst, src] matrix of normalised Lanczos-4 weights along one axis, with
// OpenCV's pixel-centre mapping x_src = (x + 0.5) * src / dst - 0.5.
torch::Tensor Lanczos4Matrix(int64_t src, int64_t dst, torch::Device device) {
  std::vector<double> m(dst * src, 0.0);
  const double scale = double(src) / dst;
  for (int64_t x = 0; x < dst; ++x) {
    const double fx = (x + 0.5) * scale - 0.5;
    const int64_t sx = static_cast<int64_t>(std::floor(fx));
    const double t = fx - sx;
    double w[kLanczosTaps], sum = 0;
    for (int k = 0; k < kLanczosTaps; ++k) {
      const double d = t + 3 - k;  // distance of tap sx - 3 + k
      if (std::abs(d) < 1e-9) {
        w[k] = 1;
      } else {
        const double pd = M_PI * d;
        w[k] = std::sin(pd) * std::sin(pd / 4) / (pd * pd / 4);
      }
      sum += w[k];
    }
    for (int k = 0; k < kLanczosTaps; ++k)
      m[x * src + ClampToEdge(sx - 3 + k, src)] += w[k] / sum;
  }
  return torch::from_blob(m.data(), {dst, src}, torch::kFloat64)
      .clone()
      .to(device);
}

torch::Tensor Lanczos4Uint8(const torch::Tensor& images, int64_t res) {
  const auto dtype = images.scalar_type();
  auto v = (images.to(torch::kFloat64) * 255).round().clamp(0, 255);
  auto rows = Lanczos4Matrix(images.size(-2), res, images.device());
  auto cols = Lanczos4Matrix(images.size(-1), res, images.device());
  auto out = torch::matmul(torch::matmul(rows, v), cols.t());
  return (out.round().clamp(0, 255) / 255).to(dtype);
}

}  // namespace

torch::Tensor ResampleImages(const torch::Tensor& images, int64_t res,
                             ResampleFilter filter) {
  const int64_t h = images.size(-2), w = images.size(-1);
  if (h == res && w == res) return images;  // as OpenCV: a copy
  if (filter == ResampleFilter::kLanczos4Uint8)
    return Lanczos4Uint8(images, res);
  if (h >= res && w >= res)
    return torch::adaptive_avg_pool2d(images, {res, res});
  namespace F = torch::nn::functional;
  auto up = F::interpolate(images, F::InterpolateFuncOptions()
                                       .size(std::vector<int64_t>{res, res})
                                       .mode(torch::kBicubic)
                                       .align_corners(false));
  return up.clamp(0, 1);
}

}  // namespace mg
