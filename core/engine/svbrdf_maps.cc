#include "core/engine/svbrdf_maps.h"

#include <torch/torch.h>

namespace mg {

namespace {
constexpr double kGamma = 2.2;

// ((t + 1) / 2)^2.2: the public gamma decoding of albedo and roughness.
torch::Tensor DecodeGamma(const torch::Tensor& t) {
  return ((t + 1) * 0.5).pow(kGamma);
}
}  // namespace

torch::Tensor ClampEncodedMaps(const torch::Tensor& maps,
                               RoughnessClamp mode) {
  if (mode == RoughnessClamp::kFull) return maps.clamp(-1, 1);
  const double lo = mode == RoughnessClamp::kLatent ? -0.5 : -0.3;
  const double hi = mode == RoughnessClamp::kLatent ? 0.5 : 1.0;
  using torch::indexing::Slice;
  auto front = maps.index({Slice(), Slice(0, channels::kRoughness)});
  auto rough = maps.index(
      {Slice(), Slice(channels::kRoughness, channels::kRoughness + 1)});
  auto back = maps.index({Slice(), Slice(channels::kSpecular, torch::indexing::None)});
  return torch::cat({front.clamp(-1, 1), rough.clamp(lo, hi),
                     back.clamp(-1, 1)},
                    1);
}

torch::Tensor ReconstructNormal(const torch::Tensor& xy, double q_eps) {
  auto nxy = xy.clamp(-1, 1);                                 // [B,2,H,W]
  // z^2 = 1 - clamp(q, 0, 1 - q_eps), written as a clamp of 1 - q: the same
  // values and gradients, but float32 holds q_eps = 1e-6 itself exactly
  // enough, while 1 - (1 - 1e-6) is off by 1%, which at horizon normals
  // moved renders by up to 5e-4 from a float64 reference.
  auto z2 = (1 - (nxy * nxy).sum(1, true)).clamp(q_eps, 1);  // [B,1,H,W]
  auto n = torch::cat({nxy, z2.sqrt()}, 1);                   // [B,3,H,W]
  return n / n.norm(2, 1, true);
}

DecodedMaps DecodeMaps(const torch::Tensor& maps, double normal_q_eps) {
  using torch::indexing::Slice;
  TORCH_CHECK(maps.dim() == 4 && maps.size(1) == channels::kCount,
              "DecodeMaps expects [B,9,H,W], got ", maps.sizes());
  DecodedMaps out;
  out.diffuse = DecodeGamma(maps.index({Slice(), Slice(0, 3)}));
  out.normal =
      ReconstructNormal(maps.index({Slice(), Slice(3, 5)}), normal_q_eps);
  out.roughness = DecodeGamma(maps.index({Slice(), Slice(5, 6)}));
  out.specular = DecodeGamma(maps.index({Slice(), Slice(6, 9)}));
  return out;
}

}  // namespace mg
