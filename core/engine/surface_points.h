// Decoded SVBRDF values and geometry at P shading points, component first,
// as the image-based-lighting shaders take them.
#pragma once

#include <torch/types.h>

namespace mg {

struct SurfacePoints {
  torch::Tensor position;   // [3,P] cm, material frame (point lights only)
  torch::Tensor normal;     // [3,P] unit
  torch::Tensor view;       // [3,P] unit, towards the camera
  torch::Tensor diffuse;    // [3,P] linear albedo
  torch::Tensor specular;   // [3,P] linear F0
  torch::Tensor roughness;  // [1,P] linear r (GGX alpha = r^2)
};

// max(a.b, 0) over the component dimension: [3,P] x [3,P] -> [1,P].
torch::Tensor ClampedDot(const torch::Tensor& a, const torch::Tensor& b);

}  // namespace mg
