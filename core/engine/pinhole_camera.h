// A pinhole camera looking at the origin of the material frame
// (docs/maps.md): it sits `tilt` degrees off the normal +z, on the -y side,
// so at tilt 0 the image is upright like the maps (row 0 = largest y).
#pragma once

#include <torch/types.h>

namespace mg {

struct PinholeCamera {
  torch::Tensor position;   // [3] float64, cm
  torch::Tensor forward;    // [3] unit, towards the origin
  torch::Tensor right;      // [3] unit, image columns grow along it
  torch::Tensor up;         // [3] unit, image rows grow against it
  double tan_half_fov = 0;  // horizontal = vertical (square frames)

  static PinholeCamera LookingAtOrigin(double tilt_deg, double distance_cm,
                                       double fov_deg);

  // Unit ray directions [3, res, res] float64 through the pixel centres.
  torch::Tensor Rays(int64_t resolution) const;
};

}  // namespace mg
