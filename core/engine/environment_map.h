// An equirectangular HDR environment prepared for image-based lighting: a
// mip pyramid for filtered radiance look-ups and an irradiance map for the
// diffuse term.
//
// Directions use the material frame of docs/maps.md (z = surface normal,
// "up" for a material lying on a table). Pixel (row i, column j) of an
// H x 2H map is the direction at polar angle theta = (i + 0.5) / H * pi
// from +z and azimuth phi = (j + 0.5) / (2H) * 2 pi from +x towards +y.
#pragma once

#include <torch/types.h>

#include "core/engine/status.h"

namespace mg {

class EnvironmentMap {
 public:
  // radiance: linear RGB [3,H,2H], finite and >= 0. Maps taller than
  // kMaxHeight are area-averaged down (previews do not need more).
  static StatusOr<EnvironmentMap> FromRadiance(
      const torch::Tensor& radiance,
      torch::TensorOptions options = torch::kFloat32);

  static constexpr int64_t kMaxHeight = 512;

  // Radiance [3,P] along unit directions [3,P], box-filtered over 4^lod
  // texels of the top level (lod [P] >= 0, trilinear between levels).
  torch::Tensor Radiance(const torch::Tensor& dirs,
                         const torch::Tensor& lod) const;

  // Irradiance E(n) = integral of L(l) max(n.l, 0) dl, [3,P] for unit
  // normals [3,P]. A constant environment L gives exactly pi L.
  torch::Tensor Irradiance(const torch::Tensor& normals) const;

  // Solid angle of a top-level texel at the equator (theta = 90 deg).
  double EquatorTexelSolidAngle() const;
  int64_t height() const { return height_; }
  int64_t num_levels() const { return num_levels_; }

 private:
  torch::Tensor levels_;      // [1,3,L,H,2H+2] pyramid at full size, wrapped
  torch::Tensor irradiance_;  // [1,3,h,2h+2] wrapped
  int64_t height_ = 0;
  int64_t num_levels_ = 0;
};

// Equirectangular texture coordinates (u, v) in [0,1)^2 of unit directions
// [3,P]: u = phi / 2pi, v = theta / pi, as [2,P].
torch::Tensor EquirectCoords(const torch::Tensor& dirs);

// Unit directions [3,H,2H] float64 of the texel centres of an H x 2H map.
torch::Tensor EquirectDirections(int64_t height);

}  // namespace mg
