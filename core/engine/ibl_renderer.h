// Renders SVBRDF maps on a square seen by a pinhole camera under an
// environment map (environment_shading.h) and an optional point light, for
// relit previews and turntables. Device-agnostic: tensors live where the
// options say.
#pragma once

#include <torch/types.h>

#include "core/engine/environment_map.h"
#include "core/engine/pinhole_camera.h"

namespace mg {

struct PointLight {
  double position_cm[3] = {0, 0, 0};
  double power[3] = {0, 0, 0};  // per RGB channel, as the flash renderer's
};

struct IblOptions {
  int64_t resolution = 512;    // square frame, pixels
  double map_size_cm = 10.88;  // side of one copy of the maps
  int tiles = 1;               // the square holds tiles x tiles copies
  double tilt_deg = 30;        // camera direction off the normal
  double fov_deg = 30;
  // 0: far enough that the square fits the frame at any rotation.
  double distance_cm = 0;
  int samples = 64;          // specular samples per pixel
  double background = 0.03;  // linear gray around the square
  bool point_light = false;
  PointLight light;
};

class IblRenderer {
 public:
  // `env` must outlive the renderer.
  IblRenderer(const EnvironmentMap* env, const IblOptions& options,
              torch::TensorOptions tensor_options = torch::kFloat32);

  // maps: encoded [1,9,H,W]; the square turned `rotation_deg` about its
  // normal (counter-clockwise seen from the camera). Linear radiance
  // [3,R,R] before clamp and gamma.
  torch::Tensor RenderLinear(const torch::Tensor& maps,
                             double rotation_deg) const;

  const PinholeCamera& camera() const { return camera_; }
  double square_size_cm() const {
    return options_.map_size_cm * options_.tiles;
  }

 private:
  const EnvironmentMap* env_;
  IblOptions options_;
  torch::TensorOptions tensor_options_;
  PinholeCamera camera_;
  torch::Tensor hits_;      // [3,R*R] ray/plane intersections (cm)
  torch::Tensor view_;      // [3,R*R] unit, towards the camera
  torch::Tensor on_plane_;  // [R*R] bool, the ray meets z = 0 in front
};

}  // namespace mg
