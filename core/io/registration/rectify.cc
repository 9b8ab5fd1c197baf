#include "core/io/registration/rectify.h"

#include <opencv2/imgproc.hpp>

namespace mg {
namespace {

cv::Point3f RegionPoint(const PlaneRegion& region, double col, double row,
                        int res) {
  const double cx = ((col + 0.5) / res - 0.5) * region.side_cm;
  const double cy = ((row + 0.5) / res - 0.5) * region.side_cm;
  return cv::Point3f(float(region.centre_x_cm + cx),
                     float(region.centre_y_cm - cy), float(region.z_cm));
}

}  // namespace

double SourcePixelsPerOutputPixel(const CameraModel& camera,
                                  const FramePose& pose,
                                  const PlaneRegion& region, int res) {
  const double c = 0.5 * (res - 1);
  const std::vector<cv::Point2f> px = ProjectToPhoto(
      {RegionPoint(region, c, c, res), RegionPoint(region, c + 1, c, res),
       RegionPoint(region, c, c + 1, res)},
      camera, pose);
  return std::max(cv::norm(px[1] - px[0]), cv::norm(px[2] - px[0]));
}

double RegionSideInPhotoPixels(const CameraModel& camera, const FramePose& pose,
                               const PlaneRegion& region) {
  const double h = 0.5 * region.side_cm;
  const auto at = [&](double x, double y) {
    return cv::Point3f(float(region.centre_x_cm + x),
                       float(region.centre_y_cm + y), float(region.z_cm));
  };
  const std::vector<cv::Point2f> px = ProjectToPhoto(
      {at(-h, h), at(h, h), at(h, -h), at(-h, -h)}, camera, pose);
  double sum = 0;
  for (int k = 0; k < 4; ++k) sum += cv::norm(px[(k + 1) % 4] - px[k]);
  return sum / 4;
}

cv::Mat RectifyPlane(const cv::Mat& photo, const CameraModel& camera,
                     const FramePose& pose, const PlaneRegion& region,
                     int res) {
  std::vector<cv::Point3f> world;
  world.reserve(size_t(res) * res);
  for (int i = 0; i < res; ++i) {
    for (int j = 0; j < res; ++j)
      world.push_back(RegionPoint(region, j, i, res));
  }
  const std::vector<cv::Point2f> px = ProjectToPhoto(world, camera, pose);
  cv::Mat map(res, res, CV_32FC2, const_cast<cv::Point2f*>(px.data()));

  cv::Mat source = photo;
  const double scale = SourcePixelsPerOutputPixel(camera, pose, region, res);
  if (scale > 1.05) {
    // Gaussian that brings the photo's frequencies below the output's
    // Nyquist limit before point sampling.
    const double sigma = 0.5 * std::sqrt(scale * scale - 1);
    cv::GaussianBlur(photo, source, cv::Size(), sigma, sigma,
                     cv::BORDER_REPLICATE);
  }
  cv::Mat out;
  cv::remap(source, out, map, cv::noArray(), cv::INTER_CUBIC,
            cv::BORDER_CONSTANT, cv::Scalar::all(0));
  if (out.depth() == CV_32F) {
    cv::min(cv::max(out, 0.0), 1.0, out);
  }
  return out;
}

}  // namespace mg
