// Matching detected tag corners to the frame's known corners by tag id and
// geometry: a homography through the tag centres predicts where each corner
// should be, and each detection's corners are assigned to the nearest
// prediction under the 8 possible orderings of a quad.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/io/registration/tag_detector.h"

namespace mg {

struct FrameCorrespondences {
  std::vector<int> tag_ids;              // frame tags used, ascending
  std::vector<cv::Point3f> frame_units;  // 4 per tag, z = 0, frame units
  std::vector<cv::Point2f> image_px;     // the matching image corners
  std::vector<int> foreign_ids;          // tag36h11 ids not on this frame
  int duplicate_ids = 0;                 // frame ids seen more than once
  int inconsistent_tags = 0;             // rejected by the geometry check
};

// Keeps frame tags (ids 0..15) seen exactly once whose corners fit the
// centre homography within 30 % of the tag's side.
FrameCorrespondences MatchFrameCorners(
    const std::vector<TagDetection>& detections);

}  // namespace mg
