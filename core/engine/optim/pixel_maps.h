// The per-pixel variable: a [1,9,R,R] tensor and how it maps to encoded maps.
// kDirect is the public form (the encoded maps themselves, clamped to [-1,1]
// when rendered). kBounded reparameterises every channel smoothly into its
// valid range (tanh), normals into a disk of radius 0.85, so no pixel can
// reach a region without gradient (the dead black pixels of a naive fit).
#pragma once

#include <torch/types.h>

namespace mg {

enum class PixelParam { kDirect, kBounded };

class PixelMaps {
 public:
  // encoded: [1,9,R,R] starting maps (in range).
  PixelMaps(const torch::Tensor& encoded, PixelParam param);

  torch::Tensor& variable() { return variable_; }  // leaf, requires grad
  torch::Tensor Encoded() const;                   // [1,9,R,R] in range

  // Public inits (docs/model-format.md §7.3): "random" (seeded) and "const".
  static torch::Tensor RandomInit(int64_t res, torch::TensorOptions opts);
  static torch::Tensor ConstInit(int64_t res, torch::TensorOptions opts);
  // The project's constant start: roughness v = 0.5 (r = 0.22) so the
  // highlight lobe is broad enough to pull on the specular channels.
  static torch::Tensor BroadConstInit(int64_t res, torch::TensorOptions opts);

 private:
  torch::Tensor variable_;
  PixelParam param_;
};

}  // namespace mg
