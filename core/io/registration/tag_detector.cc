#include "core/io/registration/tag_detector.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <opencv2/aruco.hpp>
#include <thread>

namespace mg {
namespace {

// Projective centre of a quad: where its diagonals cross.
cv::Point2d DiagonalCrossing(const std::array<cv::Point2d, 4>& q) {
  const cv::Point2d d1 = q[2] - q[0], d2 = q[3] - q[1], r = q[1] - q[0];
  const double denom = d1.x * d2.y - d1.y * d2.x;
  if (std::abs(denom) < 1e-12) return (q[0] + q[1] + q[2] + q[3]) * 0.25;
  const double s = (r.x * d2.y - r.y * d2.x) / denom;
  return q[0] + s * d1;
}

std::vector<TagDetection> DetectAprilTag(const cv::Mat& gray8) {
  apriltag_family_t* family = tag36h11_create();
  apriltag_detector_t* detector = apriltag_detector_create();
  apriltag_detector_add_family(detector, family);
  // Full-resolution quads on small photos; decimation (with edge refinement)
  // keeps 12 MP photos fast without losing corner accuracy.
  detector->quad_decimate = gray8.cols * gray8.rows > 4000000 ? 2.0f : 1.0f;
  detector->quad_sigma = 0.0f;
  detector->refine_edges = true;
  detector->nthreads =
      int(std::max(1u, std::min(4u, std::thread::hardware_concurrency())));
  cv::Mat contiguous = gray8.isContinuous() ? gray8 : gray8.clone();
  image_u8_t image = {contiguous.cols, contiguous.rows, contiguous.cols,
                      contiguous.data};
  zarray_t* found = apriltag_detector_detect(detector, &image);
  std::vector<TagDetection> detections;
  for (int i = 0; i < zarray_size(found); ++i) {
    apriltag_detection_t* det;
    zarray_get(found, i, &det);
    TagDetection tag;
    tag.id = det->id;
    // libapriltag puts pixel centres at +0.5 (measured: a 0.5 px bias in
    // both axes on synthetic photos); OpenCV puts them at integers.
    for (int k = 0; k < 4; ++k) {
      tag.corners[k] = {det->p[k][0] - 0.5, det->p[k][1] - 0.5};
    }
    tag.centre = DiagonalCrossing(tag.corners);
    detections.push_back(tag);
  }
  apriltag_detections_destroy(found);
  apriltag_detector_destroy(detector);
  tag36h11_destroy(family);
  return detections;
}

std::vector<TagDetection> DetectAruco(const cv::Mat& gray8) {
  auto dictionary =
      cv::aruco::getPredefinedDictionary(cv::aruco::DICT_APRILTAG_36h11);
  auto params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(gray8, dictionary, corners, ids, params);
  std::vector<TagDetection> detections;
  for (size_t i = 0; i < ids.size(); ++i) {
    TagDetection tag;
    tag.id = ids[i];
    for (int k = 0; k < 4; ++k) tag.corners[k] = corners[i][k];
    tag.centre = DiagonalCrossing(tag.corners);
    detections.push_back(tag);
  }
  return detections;
}

}  // namespace

const char* TagDetectorName(TagDetectorKind kind) {
  return kind == TagDetectorKind::kAprilTag ? "apriltag" : "aruco";
}

std::vector<TagDetection> DetectTags(const cv::Mat& gray8,
                                     TagDetectorKind kind) {
  return kind == TagDetectorKind::kAprilTag ? DetectAprilTag(gray8)
                                            : DetectAruco(gray8);
}

}  // namespace mg
