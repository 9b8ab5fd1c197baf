#include "core/io/registration/blur_estimate.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/io/registration/frame_geometry.h"
#include "core/io/registration/rectify.h"

namespace mg {
namespace {

constexpr double kPatchUnits = 3.0;  // tag (2) plus its white surround
// Candidate sigmas (rectified pixels): 0.25 * sqrt(2)^k, up to 16.
constexpr int kSigmaSteps = 13;
constexpr size_t kMaxTags = 6;  // spread over the ring; enough for a median

double SigmaAt(double k) { return 0.25 * std::pow(2.0, 0.5 * k); }

// Residual of the best affine fit a * model + b to `observed`.
double AffineFitResidual(const cv::Mat& model, const cv::Mat& observed) {
  const cv::Scalar mm = cv::mean(model), mo = cv::mean(observed);
  const cv::Mat dm = model - mm[0], dob = observed - mo[0];
  const double smm = dm.dot(dm), smo = dm.dot(dob), soo = dob.dot(dob);
  if (smm <= 0) return soo;
  return soo - smo * smo / smm;
}

// Best sigma (rectified pixels) for one tag, parabola-refined.
double TagBlurPx(const cv::Mat& patch, const cv::Mat& sharp) {
  std::vector<double> residual(kSigmaSteps);
  for (int s = 0; s < kSigmaSteps; ++s) {
    cv::Mat model;
    const double sigma = SigmaAt(s);
    cv::GaussianBlur(sharp, model, cv::Size(), sigma, sigma,
                     cv::BORDER_REPLICATE);
    residual[s] = AffineFitResidual(model, patch);
  }
  const int best = int(std::min_element(residual.begin(), residual.end()) -
                       residual.begin());
  double offset = 0;
  if (best > 0 && best < kSigmaSteps - 1) {
    const double a = residual[best - 1], b = residual[best],
                 c = residual[best + 1];
    const double curvature = a - 2 * b + c;
    if (curvature > 0) offset = 0.5 * (a - c) / curvature;
  }
  return SigmaAt(best + offset);
}

}  // namespace

double EstimateBlurCm(const cv::Mat& gray8, const CameraModel& camera,
                      const FramePose& pose, const std::vector<int>& tag_ids,
                      double unit_cm) {
  std::vector<double> blur_cm;
  const size_t stride = (tag_ids.size() + kMaxTags - 1) / kMaxTags;
  for (size_t t = 0; t < tag_ids.size(); t += std::max<size_t>(1, stride)) {
    const int id = tag_ids[t];
    const cv::Point2d c = FrameTagCentreUnits(id);
    PlaneRegion region;
    region.centre_x_cm = c.x * unit_cm;
    region.centre_y_cm = c.y * unit_cm;
    region.side_cm = kPatchUnits * unit_cm;
    // Rectify at the photo's native scale so the photo is neither blurred
    // further nor sharpened by the resampling.
    const double native_px = RegionSideInPhotoPixels(camera, pose, region);
    const int res = std::max(16, int(native_px + 0.5));
    cv::Mat patch;
    RectifyPlane(gray8, camera, pose, region, res).convertTo(patch, CV_32F);
    const double px_per_unit = res / kPatchUnits;
    const cv::Mat sharp = RenderTagPatch(id, kPatchUnits, px_per_unit);
    blur_cm.push_back(TagBlurPx(patch, sharp) / px_per_unit * unit_cm);
  }
  if (blur_cm.empty()) return 0;
  std::nth_element(blur_cm.begin(), blur_cm.begin() + blur_cm.size() / 2,
                   blur_cm.end());
  return blur_cm[blur_cm.size() / 2];
}

}  // namespace mg
