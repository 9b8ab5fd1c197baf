// The public 9-channel SVBRDF layout and its decoding to linear values.
//
// Encoded maps are [B, 9, H, W] in [-1, 1]: diffuse RGB (0-2), normal x,y
// (3-4), roughness (5), specular RGB (6-8). Diffuse, specular and roughness
// are gamma-2.2 encoded: linear = ((t + 1) / 2)^2.2. GGX alpha = r^2.
#pragma once

#include <torch/types.h>

namespace mg {

namespace channels {
constexpr int64_t kDiffuse = 0;    // 3 channels
constexpr int64_t kNormal = 3;     // 2 channels (x, y)
constexpr int64_t kRoughness = 5;  // 1 channel
constexpr int64_t kSpecular = 6;   // 3 channels
constexpr int64_t kCount = 9;
}  // namespace channels

// How the generator's raw output is clamped before rendering.
enum class RoughnessClamp {
  kLatent,  // new public code: channel 5 to [-0.5, 0.5], the rest to [-1, 1]
  kOld,     // old public code: channel 5 to [-0.3, 1]
  kFull,    // per-pixel refinement: every channel to [-1, 1]
};

// Clamps raw generator output [B,9,H,W] as the public latent_to_textures.
torch::Tensor ClampEncodedMaps(const torch::Tensor& maps, RoughnessClamp mode);

struct DecodedMaps {
  torch::Tensor diffuse;    // [B,3,H,W] linear albedo
  torch::Tensor normal;     // [B,3,H,W] unit normals, world frame (+Y up)
  torch::Tensor roughness;  // [B,1,H,W] linear roughness r (alpha = r^2)
  torch::Tensor specular;   // [B,3,H,W] linear specular albedo
};

// Decodes encoded maps [B,9,H,W] exactly as the public renderer does
// (normal xy clamped to [-1,1], z from 1 - min(x^2+y^2, 1 - q_eps)).
DecodedMaps DecodeMaps(const torch::Tensor& maps, double normal_q_eps = 1e-6);

// Unit normal [B,3,H,W] from encoded x,y [B,2,H,W]; q_eps = 0 for saving.
torch::Tensor ReconstructNormal(const torch::Tensor& xy, double q_eps);

}  // namespace mg
