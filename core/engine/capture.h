// A capture as the engine sees it: photos as tensors plus the flash geometry.
#pragma once

#include <torch/types.h>

#include <string>
#include <vector>

#include "core/engine/resample.h"  // ResampleImages, used with captures

namespace mg {

// Flash and camera geometry of N views, world frame of docs/maps.md, in cm.
struct Lighting {
  torch::Tensor camera_pos;   // [N,3] float64
  torch::Tensor light_pos;    // [N,3] float64
  torch::Tensor light_power;  // [3] float64, shared by all views
  double im_size_cm = 0;      // side of the square material crop

  int64_t num_views() const { return camera_pos.size(0); }
  // The views with the given indices (rows of camera_pos/light_pos).
  Lighting Select(const std::vector<int64_t>& indices) const;
};

struct Capture {
  torch::Tensor images;  // [N,3,H,W] float32 in [0,1], sRGB values as stored
  Lighting lighting;
  std::vector<std::string> names;  // one per view, e.g. "00.png"

  int64_t num_views() const { return images.size(0); }
  int64_t resolution() const { return images.size(-1); }
  Capture Select(const std::vector<int64_t>& indices) const;
};

}  // namespace mg
