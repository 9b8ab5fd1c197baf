// Resampling a square of a world plane (z = const in the marker frame) from
// a photo through the calibrated, distorted camera, in one interpolation.
#pragma once

#include <opencv2/core.hpp>

#include "core/io/registration/calibration.h"

namespace mg {

struct PlaneRegion {
  double centre_x_cm = 0, centre_y_cm = 0;
  double side_cm = 0;  // square, axis-aligned
  double z_cm = 0;     // marker frame: the material lies at z = -depth
};

// Output pixel (row i, col j) is the world point
// (cx + c_j, cy - c_i, z) with c_k = ((k + 0.5) / res - 0.5) * side, the
// renderer's pixel convention. Photos seen at a coarser scale than the
// output are low-pass filtered first. Bicubic, clamped to [0, 1] for
// float input; outside the photo is 0.
cv::Mat RectifyPlane(const cv::Mat& photo, const CameraModel& camera,
                     const FramePose& pose, const PlaneRegion& region, int res);

// Photo pixels per output pixel at the region's centre (the scale at which
// the photo sees the plane when rectified to `res`).
double SourcePixelsPerOutputPixel(const CameraModel& camera,
                                  const FramePose& pose,
                                  const PlaneRegion& region, int res);

// Photo pixels across the region's side (mean of its 4 projected edges).
double RegionSideInPhotoPixels(const CameraModel& camera, const FramePose& pose,
                               const PlaneRegion& region);

}  // namespace mg
