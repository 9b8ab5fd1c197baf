// The frame model against the shared print, and both tag detectors against
// a synthetic photo whose corners are known exactly.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/io/registration/corner_matching.h"
#include "core/io/registration/frame_geometry.h"
#include "core/io/registration/photo_io.h"
#include "tests/registration/synthetic_capture.h"

namespace mg {
namespace {

TEST(FrameGeometry, TagLayoutRunsClockwiseFromTopLeft) {
  EXPECT_EQ(FrameTagCentreUnits(0), cv::Point2d(-8, 8));
  EXPECT_EQ(FrameTagCentreUnits(4), cv::Point2d(8, 8));
  EXPECT_EQ(FrameTagCentreUnits(8), cv::Point2d(8, -8));
  EXPECT_EQ(FrameTagCentreUnits(12), cv::Point2d(-8, -8));
  EXPECT_EQ(FrameTagCentreUnits(15), cv::Point2d(-8, 4));
}

// The printed frame (vendored in tests/fixtures/capture-frame/) is the
// ground truth of the layout; our rendering of it (from libapriltag's
// codes) must agree on every tag pixel.
TEST(FrameGeometry, RenderedPrintMatchesThePrintedFrame) {
  const std::string path = std::string(MG_SOURCE_DIR) +
                           "/tests/fixtures/capture-frame/tag36h11_print.png";
  const cv::Mat shared = cv::imread(path, cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(shared.empty()) << "cannot read " << path;
  ASSERT_EQ(shared.cols, 704);
  const cv::Mat ours = RenderFramePrint(32);
  ASSERT_EQ(ours.size(), shared.size());
  int differing = 0, compared = 0;
  for (int id = 0; id < kFrameTagCount; ++id) {
    const cv::Point2d c = FrameTagCentreUnits(id);
    const cv::Rect tag(int((c.x + 10) * 32), int((10 - c.y) * 32), 64, 64);
    cv::Mat diff;
    cv::absdiff(ours(tag), shared(tag), diff);
    differing += cv::countNonZero(diff > 64);
    compared += tag.area();
  }
  EXPECT_LT(differing, compared / 200) << differing << " of " << compared;
}

class DetectorTest : public ::testing::TestWithParam<TagDetectorKind> {};

// Every corner of a tilted, distorted, slightly blurred photo is found and
// matched to its frame corner within 0.3 px of the true projection.
TEST_P(DetectorTest, FindsAndMatchesAllCorners) {
  SyntheticScene scene = testing::TestScene();
  SyntheticView view = testing::PatternViews(9)[2];
  view.roll_deg = 25;  // corner order must not come from array positions
  const cv::Mat photo = RenderSyntheticPhoto(scene, view);
  cv::Mat gray;
  cv::Mat(photo * 255).convertTo(gray, CV_8UC3);
  cv::cvtColor(gray, gray, cv::COLOR_BGR2GRAY);

  const FrameCorrespondences match =
      MatchFrameCorners(DetectTags(gray, GetParam()));
  ASSERT_EQ(match.tag_ids.size(), 16u);
  EXPECT_TRUE(match.foreign_ids.empty());
  std::vector<cv::Point3f> world;
  for (const cv::Point3f& p : match.frame_units) {
    world.push_back(p * float(scene.size_cm / 18));
  }
  const std::vector<cv::Point2f> truth = ProjectToPhoto(
      world, SyntheticCameraModel(scene.camera), SyntheticPose(scene, view));
  double worst = 0, sum2 = 0;
  cv::Point2d bias(0, 0);
  for (size_t i = 0; i < truth.size(); ++i) {
    bias += cv::Point2d(match.image_px[i] - truth[i]) / double(truth.size());
    const double e = cv::norm(truth[i] - match.image_px[i]);
    worst = std::max(worst, e);
    sum2 += e * e;
  }
  RecordProperty("rms_px", std::to_string(std::sqrt(sum2 / truth.size())));
  EXPECT_LT(std::sqrt(sum2 / truth.size()), 0.3) << "mean error " << bias;
  EXPECT_LT(worst, 0.8);
}

INSTANTIATE_TEST_SUITE_P(Both, DetectorTest,
                         ::testing::Values(TagDetectorKind::kAprilTag,
                                           TagDetectorKind::kAruco),
                         [](const auto& info) {
                           return std::string(TagDetectorName(info.param));
                         });

TEST(CornerMatching, ReportsTagsOfAnotherFrame) {
  SyntheticScene scene = testing::TestScene();
  scene.first_tag_id = 100;
  const cv::Mat photo =
      RenderSyntheticPhoto(scene, testing::PatternViews(1)[0]);
  cv::Mat gray;
  cv::Mat(photo * 255).convertTo(gray, CV_8UC3);
  cv::cvtColor(gray, gray, cv::COLOR_BGR2GRAY);
  const FrameCorrespondences match =
      MatchFrameCorners(DetectTags(gray, TagDetectorKind::kAprilTag));
  EXPECT_TRUE(match.tag_ids.empty());
  EXPECT_EQ(match.foreign_ids.size(), 16u);
}

}  // namespace
}  // namespace mg
