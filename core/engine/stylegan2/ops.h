// The StyleGAN2 operations of docs/model-format.md §2, on batched tensors.
// Modulation is applied to the activations (x * s, shared weight, outputs
// scaled by the demodulation coefficients), which equals per-sample
// weights W * s * d without building them.
#pragma once

#include <torch/types.h>

namespace mg::stylegan2 {

// Style affine with the run-time +1: w [B,w_dim] -> s [B,Cin].
// weight [Cin,w_dim] (stored, gain 1/sqrt(w_dim) applied here), bias [Cin].
torch::Tensor Styles(const torch::Tensor& w, const torch::Tensor& weight,
                     const torch::Tensor& bias);

// d[b,o] = 1/sqrt(sum_i s[b,i]^2 * weight_sq[o,i] + 1e-8); weight_sq [Cout,Cin]
// holds sum over taps of the gained weight squared.
torch::Tensor DemodCoefficients(const torch::Tensor& s,
                                const torch::Tensor& weight_sq);

// Modulated, demodulated 3x3 conv, zero padding 1. x [B,Cin,H,W],
// weight [Cout,Cin,3,3] (OIHW, gain applied) -> [B,Cout,H,W].
torch::Tensor ModulatedConv3x3(const torch::Tensor& x, const torch::Tensor& s,
                               const torch::Tensor& weight,
                               const torch::Tensor& weight_sq);

// The up-conv of §2.6 (transposed conv stride 2 with the spatially flipped
// taps, then the 4x4 blur with padding 1) is linear in x, so it equals one
// 6x6 stride-2 filter, whose four output phases are 3x3 convs of x. This
// builds them once: hwio [3,3,Cin,Cout] (gain applied), kernel [1,1,4,4]
// -> [4*Cout,Cin,3,3], channel 4*o + 2*p + q for output pixel (2c+p, 2r+q).
torch::Tensor UpConvPhaseWeights(const torch::Tensor& hwio,
                                 const torch::Tensor& kernel);

// Modulated, demodulated up-conv with phase weights from UpConvPhaseWeights:
// one ordinary 3x3 conv and a pixel shuffle. x [B,Cin,H,W] -> [B,Cout,2H,2W].
torch::Tensor ModulatedUpConv3x3(const torch::Tensor& x, const torch::Tensor& s,
                                 const torch::Tensor& phase_weight,
                                 const torch::Tensor& weight_sq);

// The same up-conv as §2.6 spells it: transposed conv then the blur, with
// 1/4 of the phase form's multiply-adds plus a depthwise blur, which is
// faster where the channels are many and the blur's pass over memory is
// cheap by comparison. transposed_weight from UpConvTransposedWeights,
// kernel [1,1,4,4].
torch::Tensor UpConvTransposedWeights(const torch::Tensor& hwio);
torch::Tensor ModulatedUpConvTransposed3x3(
    const torch::Tensor& x, const torch::Tensor& s,
    const torch::Tensor& transposed_weight, const torch::Tensor& kernel,
    const torch::Tensor& weight_sq);

// ToRGB: 1x1 modulated conv without demodulation, plus bias.
// x [B,Cin,H,W], weight [C,Cin,1,1] (gain applied), bias [C].
torch::Tensor ModulatedToRgb(const torch::Tensor& x, const torch::Tensor& s,
                             const torch::Tensor& weight,
                             const torch::Tensor& bias);

// y + noise * strength, then lrelu(. + bias) * sqrt(2).
// noise [B or 1,1,H,W], strength a 0-d tensor, bias [C].
torch::Tensor NoiseBiasActivation(const torch::Tensor& y,
                                  const torch::Tensor& noise,
                                  const torch::Tensor& strength,
                                  const torch::Tensor& bias);

// upfirdn up=2 of the running image: zero insertion, pad 2 top/left and 1
// bottom/right, cross-correlate with kernel [1,1,4,4]. [B,C,H,W] -> 2H x 2W.
torch::Tensor UpsampleSkip(const torch::Tensor& img,
                           const torch::Tensor& kernel);

// max(x, 0.2 x) * sqrt(2).
torch::Tensor LeakyReluGain(const torch::Tensor& x);

}  // namespace mg::stylegan2
