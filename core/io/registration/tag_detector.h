// tag36h11 detection with either libapriltag or OpenCV's aruco module. The
// two report corners in different orders; callers match them by geometry
// (corner_matching.h), never by array position.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace mg {

enum class TagDetectorKind {
  kAprilTag,  // libapriltag 3 (default: more accurate and faster, see docs)
  kAruco,     // OpenCV aruco DICT_APRILTAG_36h11, sub-pixel corner refinement
};

const char* TagDetectorName(TagDetectorKind kind);

struct TagDetection {
  int id = -1;
  std::array<cv::Point2d, 4> corners;  // image pixels, detector's order
  cv::Point2d centre;                  // intersection of the quad's diagonals
};

// Detects tag36h11 markers in an 8-bit grey image (any id, any count).
std::vector<TagDetection> DetectTags(const cv::Mat& gray8,
                                     TagDetectorKind kind);

}  // namespace mg
