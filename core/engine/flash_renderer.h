// Differentiable point-light renderer of the public MaterialGAN pipeline:
// GGX, spherical-Gaussian Schlick Fresnel, Smith-Schlick G, diffuse times
// (1 - specular), inverse-square falloff, clamp(1e-6, 1)^(1/2.2).
#pragma once

#include <torch/types.h>

#include "core/engine/capture.h"

namespace mg {

class FlashRenderer {
 public:
  // Precomputes the per-pixel geometry (view/light/half vectors, squared
  // light distance) for `resolution`^2 pixels; dtype/device from `options`.
  FlashRenderer(const Lighting& lighting, int64_t resolution,
                torch::TensorOptions options = torch::kFloat32);

  // maps: encoded [B,9,H,W] (H = W = resolution), used as given.
  // light_power: optional [3] or per-batch [B,3] override (optimised light).
  // Returns gamma-encoded renders [B,N,3,H,W] in [1e-6^(1/2.2), 1].
  torch::Tensor Render(const torch::Tensor& maps,
                       const torch::Tensor& light_power = {}) const;

  // Linear radiance before clamp and gamma, [B,N,3,H,W].
  torch::Tensor RenderLinear(const torch::Tensor& maps,
                             const torch::Tensor& light_power = {}) const;

  int64_t resolution() const { return resolution_; }
  int64_t num_views() const { return view_dir_.size(0); }
  const torch::Tensor& light_power() const { return light_power_; }

 private:
  int64_t resolution_;
  torch::Tensor view_dir_;   // [N,3,H,W] unit v
  torch::Tensor light_dir_;  // [N,3,H,W] unit l
  torch::Tensor half_dir_;   // [N,3,H,W] unit h
  torch::Tensor fresnel_w_;  // [N,1,H,W] 2^((-5.55473 vh - 6.98316) vh)
  torch::Tensor inv_dist2_;  // [N,1,H,W] 1 / |L - p|^2
  torch::Tensor light_power_;  // [3]
};

// Gamma encoding of the public code: clamp(x, 1e-6, 1)^(1/2.2).
torch::Tensor GammaEncode(const torch::Tensor& linear);

}  // namespace mg
