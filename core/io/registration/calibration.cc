#include "core/io/registration/calibration.h"

#include <opencv2/calib3d.hpp>
#include <string>

namespace mg {
namespace {

constexpr int kPhotosForFullModel = 3;

std::vector<cv::Point3f> ToCm(const std::vector<cv::Point3f>& units,
                              double unit_cm) {
  std::vector<cv::Point3f> cm;
  cm.reserve(units.size());
  for (const cv::Point3f& p : units) cm.push_back(p * float(unit_cm));
  return cm;
}

}  // namespace

cv::Vec3d FramePose::CameraCentre() const {
  cv::Matx33d r;
  cv::Rodrigues(rvec, r);
  return -(r.t() * tvec);
}

std::vector<cv::Point2f> ProjectToPhoto(const std::vector<cv::Point3f>& world,
                                        const CameraModel& camera,
                                        const FramePose& pose) {
  std::vector<cv::Point2f> px;
  if (world.empty()) return px;
  cv::projectPoints(world, pose.rvec, pose.tvec, camera.k, camera.distortion,
                    px);
  return px;
}

StatusOr<Calibration> CalibrateFrameCamera(
    const std::vector<const FrameCorrespondences*>& photos, double unit_cm,
    cv::Size image_size) {
  if (photos.empty()) {
    return FailedPreconditionError("calibration needs at least one photo");
  }
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  for (const FrameCorrespondences* photo : photos) {
    object.push_back(ToCm(photo->frame_units, unit_cm));
    image.push_back(photo->image_px);
  }
  // A typical phone main camera (26 mm equivalent) starts the solver; the
  // tilts of hand-held photos then pin the focal length down.
  const double f0 = 0.75 * std::max(image_size.width, image_size.height);
  cv::Mat k = (cv::Mat_<double>(3, 3) << f0, 0, 0.5 * image_size.width, 0, f0,
               0.5 * image_size.height, 0, 0, 1);
  cv::Mat distortion = cv::Mat::zeros(1, 5, CV_64F);
  int flags = cv::CALIB_USE_INTRINSIC_GUESS | cv::CALIB_FIX_ASPECT_RATIO |
              cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_K3;
  if (photos.size() < kPhotosForFullModel) {
    flags |= cv::CALIB_FIX_PRINCIPAL_POINT | cv::CALIB_FIX_K2;
  }
  std::vector<cv::Mat> rvecs, tvecs;
  try {
    cv::calibrateCamera(
        object, image, image_size, k, distortion, rvecs, tvecs, flags,
        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100,
                         1e-10));
  } catch (const cv::Exception& e) {
    return InternalError(std::string("camera calibration failed: ") + e.what());
  }
  Calibration result;
  result.camera.k = cv::Matx33d(k);
  result.camera.distortion = distortion;
  result.camera.image_size = image_size;
  for (size_t i = 0; i < photos.size(); ++i) {
    FramePose pose;
    pose.rvec = cv::Vec3d(rvecs[i]);
    pose.tvec = cv::Vec3d(tvecs[i]);
    const std::vector<cv::Point2f> px =
        ProjectToPhoto(object[i], result.camera, pose);
    double sum = 0;
    for (size_t j = 0; j < px.size(); ++j) {
      const cv::Point2f d = px[j] - image[i][j];
      sum += d.dot(d);
    }
    pose.rms_px = std::sqrt(sum / double(px.size()));
    result.poses.push_back(pose);
  }
  return result;
}

}  // namespace mg
