#include "core/engine/stylegan2/ops.h"

#include <torch/torch.h>

#include <cmath>

namespace mg::stylegan2 {
namespace {

constexpr double kDemodEps = 1e-8;
const double kSqrt2 = std::sqrt(2.0);

torch::Tensor PerChannel(const torch::Tensor& v) {  // [B,C] -> [B,C,1,1]
  return v.unsqueeze(-1).unsqueeze(-1);
}

// [1,1,4,4] -> [C,1,4,4] for a depthwise (groups = C) conv.
torch::Tensor Depthwise(const torch::Tensor& kernel, int64_t channels) {
  return kernel.reshape({1, 1, 4, 4}).expand({channels, 1, 4, 4}).contiguous();
}

}  // namespace

torch::Tensor Styles(const torch::Tensor& w, const torch::Tensor& weight,
                     const torch::Tensor& bias) {
  const double gain = 1.0 / std::sqrt(static_cast<double>(weight.size(1)));
  return torch::addmm(bias + 1.0, w, weight.t(), /*beta=*/1.0, /*alpha=*/gain);
}

torch::Tensor DemodCoefficients(const torch::Tensor& s,
                                const torch::Tensor& weight_sq) {
  return torch::rsqrt(torch::mm(s.square(), weight_sq.t()) + kDemodEps);
}

torch::Tensor ModulatedConv3x3(const torch::Tensor& x, const torch::Tensor& s,
                               const torch::Tensor& weight,
                               const torch::Tensor& weight_sq) {
  torch::Tensor y = torch::conv2d(x * PerChannel(s), weight, /*bias=*/{},
                                  /*stride=*/1, /*padding=*/1);
  return y * PerChannel(DemodCoefficients(s, weight_sq));
}

torch::Tensor Blur(const torch::Tensor& z, const torch::Tensor& kernel) {
  const int64_t c = z.size(1);
  return torch::conv2d(z, Depthwise(kernel, c), /*bias=*/{}, /*stride=*/1,
                       /*padding=*/1, /*dilation=*/1, /*groups=*/c);
}

torch::Tensor ModulatedUpConv3x3(const torch::Tensor& x, const torch::Tensor& s,
                                 const torch::Tensor& weight,
                                 const torch::Tensor& weight_sq,
                                 const torch::Tensor& blur_kernel) {
  // [B,Cout,2H+1,2W+1]
  torch::Tensor z = torch::conv_transpose2d(x * PerChannel(s), weight,
                                            /*bias=*/{}, /*stride=*/2);
  return Blur(z, blur_kernel) * PerChannel(DemodCoefficients(s, weight_sq));
}

torch::Tensor ModulatedToRgb(const torch::Tensor& x, const torch::Tensor& s,
                             const torch::Tensor& weight,
                             const torch::Tensor& bias) {
  return torch::conv2d(x * PerChannel(s), weight, bias);
}

torch::Tensor LeakyReluGain(const torch::Tensor& x) {
  return torch::leaky_relu(x, 0.2) * kSqrt2;
}

torch::Tensor NoiseBiasActivation(const torch::Tensor& y,
                                  const torch::Tensor& noise,
                                  const torch::Tensor& strength,
                                  const torch::Tensor& bias) {
  return LeakyReluGain(y + noise * strength + bias.view({1, -1, 1, 1}));
}

torch::Tensor UpsampleSkip(const torch::Tensor& img,
                           const torch::Tensor& kernel) {
  // A stride-2 transposed conv is zero insertion followed by a full
  // correlation with the flipped kernel; padding 1 crops it to the
  // (2, 1) padded window of upfirdn.
  const int64_t c = img.size(1);
  return torch::conv_transpose2d(img, Depthwise(kernel.flip({2, 3}), c),
                                 /*bias=*/{}, /*stride=*/2, /*padding=*/1,
                                 /*output_padding=*/0, /*groups=*/c);
}

}  // namespace mg::stylegan2
