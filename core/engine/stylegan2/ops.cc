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

torch::Tensor UpConvPhaseWeights(const torch::Tensor& hwio,
                                 const torch::Tensor& kernel) {
  const int64_t cin = hwio.size(2), cout = hwio.size(3);
  const torch::Tensor w = hwio.to(torch::kFloat64);
  const torch::Tensor k = kernel.reshape({4, 4}).to(torch::kFloat64);
  // Per axis: out[y] = sum_a x[a] G[y - 2a] with G[m] = sum_j K[j] w'[m+j-1]
  // and w'[u] = W[2 - u] (flipped taps), so tap t of W lands at
  // m = (2 - t) - j + 1 in [-2, 3]; g is indexed by m + 2.
  torch::Tensor g = torch::zeros({6, 6, cin, cout}, w.options());
  for (int t = 0; t < 3; ++t) {
    for (int v = 0; v < 3; ++v) {
      for (int j = 0; j < 4; ++j) {
        for (int l = 0; l < 4; ++l) {
          const int m = (2 - t) - j + 1 + 2, n = (2 - v) - l + 1 + 2;
          g[m][n] += k[j][l] * w[t][v];
        }
      }
    }
  }
  // Phase (p, q), tap (e, f) of a padding-1 cross-correlation reads
  // x[c + e - 1], i.e. G[2 (1 - e) + p].
  torch::Tensor phases = torch::empty({cout, 2, 2, cin, 3, 3}, w.options());
  for (int p = 0; p < 2; ++p) {
    for (int q = 0; q < 2; ++q) {
      for (int e = 0; e < 3; ++e) {
        for (int f = 0; f < 3; ++f) {
          phases.select(1, p).select(1, q).select(-2, e).select(-1, f).copy_(
              g[2 * (1 - e) + p + 2][2 * (1 - f) + q + 2].t());
        }
      }
    }
  }
  return phases.reshape({4 * cout, cin, 3, 3}).to(hwio.dtype()).contiguous();
}

torch::Tensor ModulatedUpConv3x3(const torch::Tensor& x, const torch::Tensor& s,
                                 const torch::Tensor& phase_weight,
                                 const torch::Tensor& weight_sq) {
  // [B,4*Cout,H,W] -> [B,Cout,2H,2W]
  torch::Tensor y = torch::pixel_shuffle(
      torch::conv2d(x * PerChannel(s), phase_weight, /*bias=*/{},
                    /*stride=*/1, /*padding=*/1),
      2);
  return y * PerChannel(DemodCoefficients(s, weight_sq));
}

torch::Tensor UpConvTransposedWeights(const torch::Tensor& hwio) {
  // conv_transpose2d adds x[i,a,b] * w[i,o,u,v] at (2a+u, 2b+v); §2.6 wants
  // the tap W[2-u, 2-v, i, o] there.
  return hwio.flip({0, 1}).permute({2, 3, 0, 1}).contiguous();
}

torch::Tensor ModulatedUpConvTransposed3x3(
    const torch::Tensor& x, const torch::Tensor& s,
    const torch::Tensor& transposed_weight, const torch::Tensor& kernel,
    const torch::Tensor& weight_sq) {
  // (2H+1)^2, zero-padded by 1 and blurred (4x4, valid) -> 2H x 2H.
  torch::Tensor z =
      torch::conv_transpose2d(x * PerChannel(s), transposed_weight, /*bias=*/{},
                              /*stride=*/2);
  const int64_t c = z.size(1);
  torch::Tensor y = torch::conv2d(z, Depthwise(kernel, c), /*bias=*/{},
                                  /*stride=*/1, /*padding=*/1, /*dilation=*/1,
                                  /*groups=*/c);
  return y * PerChannel(DemodCoefficients(s, weight_sq));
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
