// The BRDF terms of the public MaterialGAN renderer (docs/maps.md), shared
// by the flash renderer and the image-based-lighting renderer. Every term
// keeps the public +1e-6 guards, so both renderers shade the same BRDF.
#pragma once

#include <torch/types.h>

namespace mg {

// GGX normal distribution D(n.h) for alpha = r^2:
// alpha^2 / (pi ((n.h)^2 (alpha^2 - 1) + 1)^2 + 1e-6).
torch::Tensor GgxD(const torch::Tensor& nh, const torch::Tensor& alpha);

// Smith-Schlick k = alpha / 2 + 1e-6.
torch::Tensor SmithK(const torch::Tensor& alpha);

// Smith-Schlick G1(c) = c / (c (1 - k) + k).
torch::Tensor SmithG1(const torch::Tensor& cos_theta, const torch::Tensor& k);

// Spherical-Gaussian Schlick weight 2^((-5.55473 v.h - 6.98316) v.h).
torch::Tensor FresnelWeight(const torch::Tensor& vh);

// F = F0 + (1 - F0) * weight, with the weight of FresnelWeight.
torch::Tensor SchlickF(const torch::Tensor& specular,
                       const torch::Tensor& fresnel_weight);

// f_s = D F G / (4 (n.v)(n.l) + 1e-6).
torch::Tensor SpecularLobe(const torch::Tensor& D, const torch::Tensor& F,
                           const torch::Tensor& G, const torch::Tensor& nv,
                           const torch::Tensor& nl);

// f_d = diffuse / pi * (1 - specular): the specular layer's energy is
// taken from the diffuse one.
torch::Tensor DiffuseLobe(const torch::Tensor& diffuse,
                          const torch::Tensor& specular);

}  // namespace mg
