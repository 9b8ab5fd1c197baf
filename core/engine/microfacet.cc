#include "core/engine/microfacet.h"

#include <torch/torch.h>

#include <cmath>

namespace mg {

torch::Tensor GgxD(const torch::Tensor& nh, const torch::Tensor& alpha) {
  auto a2 = alpha * alpha;
  auto nh2 = nh * nh;
  auto denom = nh2 * a2 + 1 - nh2;
  return a2 / (M_PI * denom * denom + 1e-6);
}

torch::Tensor SmithK(const torch::Tensor& alpha) { return alpha * 0.5 + 1e-6; }

torch::Tensor SmithG1(const torch::Tensor& cos_theta, const torch::Tensor& k) {
  return cos_theta / (cos_theta * (1 - k) + k);
}

torch::Tensor FresnelWeight(const torch::Tensor& vh) {
  return torch::pow(2.0, (-5.55473 * vh - 6.98316) * vh);
}

torch::Tensor SchlickF(const torch::Tensor& specular,
                       const torch::Tensor& fresnel_weight) {
  return specular + (1 - specular) * fresnel_weight;
}

torch::Tensor SpecularLobe(const torch::Tensor& D, const torch::Tensor& F,
                           const torch::Tensor& G, const torch::Tensor& nv,
                           const torch::Tensor& nl) {
  return D * F * G / (4 * nv * nl + 1e-6);
}

torch::Tensor DiffuseLobe(const torch::Tensor& diffuse,
                          const torch::Tensor& specular) {
  return diffuse / M_PI * (1 - specular);
}

}  // namespace mg
