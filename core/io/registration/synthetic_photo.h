// Synthetic hand-held flash photos of the capture frame over a material,
// with known camera intrinsics, distortion and pose: the ground truth for
// the registration tests and benchmarks.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "core/io/registration/calibration.h"

namespace mg {

struct SyntheticCamera {
  int width = 1200, height = 900;
  double focal_px = 1000, cx = 600, cy = 450;
  double k1 = 0, k2 = 0;  // radial distortion (OpenCV model)
};

struct SyntheticView {
  cv::Vec3d camera_cm;           // capture world frame (material at z = 0)
  cv::Vec3d target_cm{0, 0, 0};  // the point the camera looks at
  double roll_deg = 0;           // about the viewing axis
  double blur_px = 0;            // Gaussian sigma, photo pixels
  double noise = 0;              // Gaussian sigma, in [0,1] units
  double vignetting = 0;         // brightness loss at the image corners
  double highlight = 0.4;        // peak of the material's flash highlight
};

struct SyntheticScene {
  double size_cm = 17;   // outer extent of the marker ring
  double depth_cm = 0;   // material below the marker plane
  cv::Mat material;      // CV_32FC3 BGR, covers the cut-out (12 x 12 units)
  int first_tag_id = 0;  // another frame when != 0
  std::vector<int> hidden_tags;  // ring positions left blank
  SyntheticCamera camera;
  int supersample = 2;  // per axis, box-filtered down
};

// View k of the 3 x 3 flash-position pattern (row-major from top-left,
// repeating after 9): the camera 27-29 cm above the frame, aimed a little
// past the centre and rolled, as hand-held photos are. The image
// degradations are the caller's: tests and benchmarks want different ones.
SyntheticView PatternView(int k, double blur_px, double noise,
                          double vignetting);

// A smooth, detailed colour texture, size x size, CV_32FC3 in [0.1, 0.9].
cv::Mat MakeMaterialTexture(int size, uint64_t seed);

// The photo, CV_32FC3 BGR in [0,1] (quantise to write it).
cv::Mat RenderSyntheticPhoto(const SyntheticScene& scene,
                             const SyntheticView& view);

// The true camera model and marker-frame pose of a view.
CameraModel SyntheticCameraModel(const SyntheticCamera& camera);
FramePose SyntheticPose(const SyntheticScene& scene, const SyntheticView& view);

// The material's texture resampled to the registration crop (renderer's
// pixel convention): what a perfect rectification would return, CV_32FC3.
cv::Mat SyntheticMaterialCrop(const SyntheticScene& scene, double crop_fraction,
                              int res);

}  // namespace mg
