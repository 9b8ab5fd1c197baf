#include "core/io/registration/corner_matching.h"

#include <map>
#include <opencv2/calib3d.hpp>

#include "core/io/registration/frame_geometry.h"

namespace mg {
namespace {

// Detected corner index for each frame corner, over the 4 rotations and 2
// windings of a quad, minimising the summed squared distance.
std::array<int, 4> BestOrdering(const std::array<cv::Point2d, 4>& detected,
                                const std::array<cv::Point2d, 4>& predicted,
                                double* max_distance) {
  std::array<int, 4> best{0, 1, 2, 3};
  double best_cost = 1e300;
  for (int winding = 0; winding < 2; ++winding) {
    for (int shift = 0; shift < 4; ++shift) {
      std::array<int, 4> order;
      double cost = 0, worst = 0;
      for (int k = 0; k < 4; ++k) {
        order[k] = winding == 0 ? (k + shift) % 4 : (shift - k + 4) % 4;
        const cv::Point2d d = detected[order[k]] - predicted[k];
        cost += d.dot(d);
        worst = std::max(worst, std::sqrt(d.dot(d)));
      }
      if (cost < best_cost) {
        best_cost = cost;
        best = order;
        *max_distance = worst;
      }
    }
  }
  return best;
}

}  // namespace

FrameCorrespondences MatchFrameCorners(
    const std::vector<TagDetection>& detections) {
  FrameCorrespondences out;
  std::map<int, std::vector<const TagDetection*>> by_id;
  for (const TagDetection& det : detections) {
    if (det.id >= 0 && det.id < kFrameTagCount) {
      by_id[det.id].push_back(&det);
    } else {
      out.foreign_ids.push_back(det.id);
    }
  }
  std::vector<const TagDetection*> unique;
  std::vector<cv::Point2f> centres_units, centres_px;
  for (const auto& [id, dets] : by_id) {
    if (dets.size() != 1) {
      ++out.duplicate_ids;
      continue;
    }
    unique.push_back(dets[0]);
    const cv::Point2d c = FrameTagCentreUnits(id);
    centres_units.emplace_back(float(c.x), float(c.y));
    centres_px.emplace_back(dets[0]->centre);
  }
  if (unique.size() < 4) return out;
  // Tags are 4 units apart: a false detection moves its centre by far more
  // than distortion bends a correct one.
  double span = 0;
  for (const TagDetection* det : unique) {
    span = std::max(span, cv::norm(det->corners[0] - det->corners[2]));
  }
  cv::Mat inliers;
  const cv::Mat h = cv::findHomography(centres_units, centres_px, cv::RANSAC,
                                       0.5 * span, inliers);
  if (h.empty()) {
    out.inconsistent_tags = int(unique.size());
    return out;
  }
  for (size_t i = 0; i < unique.size(); ++i) {
    const TagDetection& det = *unique[i];
    const auto corners = FrameTagCornersUnits(det.id);
    std::vector<cv::Point2d> units(corners.begin(), corners.end()), px;
    cv::perspectiveTransform(units, px, h);
    std::array<cv::Point2d, 4> predicted{px[0], px[1], px[2], px[3]};
    const double side = cv::norm(predicted[0] - predicted[1]);
    double worst = 0;
    const std::array<int, 4> order =
        BestOrdering(det.corners, predicted, &worst);
    if (!inliers.at<uchar>(int(i)) || worst > 0.3 * side) {
      ++out.inconsistent_tags;
      continue;
    }
    out.tag_ids.push_back(det.id);
    for (int k = 0; k < 4; ++k) {
      out.frame_units.emplace_back(float(corners[k].x), float(corners[k].y),
                                   0.f);
      out.image_px.emplace_back(det.corners[order[k]]);
    }
  }
  return out;
}

}  // namespace mg
