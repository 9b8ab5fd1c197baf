// Joint calibration of one phone camera from the frame corners seen in all
// photos (planar target, z = 0), and each photo's pose.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "core/engine/status.h"
#include "core/io/registration/corner_matching.h"

namespace mg {

struct CameraModel {
  cv::Matx33d k;       // pinhole intrinsics, pixels
  cv::Mat distortion;  // [1,5] k1 k2 p1 p2 k3 (OpenCV's model)
  cv::Size image_size;
};

struct FramePose {
  cv::Vec3d rvec, tvec;  // marker frame (cm) -> camera
  double rms_px = 0;     // reprojection error of this photo's corners

  cv::Vec3d CameraCentre() const;  // -R^T t, marker frame, cm
};

struct Calibration {
  CameraModel camera;
  std::vector<FramePose> poses;  // one per photo given
};

// Calibrates from >= 1 photo of the same size. With fewer than 3 photos
// the principal point stays at the image centre and only k1 is free; from
// 3 on, the principal point and k1, k2 are free. Square pixels and zero
// tangential distortion always (phone cameras).
StatusOr<Calibration> CalibrateFrameCamera(
    const std::vector<const FrameCorrespondences*>& photos, double unit_cm,
    cv::Size image_size);

// Pixel positions of world points (cm, marker frame) in a photo.
std::vector<cv::Point2f> ProjectToPhoto(const std::vector<cv::Point3f>& world,
                                        const CameraModel& camera,
                                        const FramePose& pose);

}  // namespace mg
