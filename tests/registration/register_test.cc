// RegisterPhotos end to end on synthetic photos with known cameras.
#include "core/io/registration/register.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/io/registration/rectify.h"
#include "tests/registration/synthetic_capture.h"

namespace mg {
namespace {

using testing::OptionsFor;
using testing::PatternViews;
using testing::TempDir;
using testing::TestScene;
using testing::WritePhoto;

cv::Mat TensorToGray(const torch::Tensor& chw) {  // [3,H,W] RGB
  const torch::Tensor hwc = chw.permute({1, 2, 0}).contiguous();
  cv::Mat rgb(int(hwc.size(0)), int(hwc.size(1)), CV_32FC3,
              hwc.data_ptr<float>());
  cv::Mat gray;
  cv::cvtColor(rgb, gray, cv::COLOR_RGB2GRAY);
  return gray.clone();
}

// Zero-mean normalised cross-correlation.
double Zncc(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat da = a - cv::mean(a)[0], db = b - cv::mean(b)[0];
  return da.dot(db) / std::sqrt(da.dot(da) * db.dot(db));
}

// Largest sub-pixel displacement between the quadrants of two images.
double WorstQuadrantShift(const cv::Mat& a, const cv::Mat& b,
                          std::string* shifts) {
  const int h = a.rows / 2;
  cv::Mat window;
  cv::createHanningWindow(window, cv::Size(h, h), CV_32F);
  double worst = 0;
  for (int qi = 0; qi < 2; ++qi) {
    for (int qj = 0; qj < 2; ++qj) {
      const cv::Rect q(qj * h, qi * h, h, h);
      cv::Mat qa, qb;
      a(q).convertTo(qa, CV_64F);
      b(q).convertTo(qb, CV_64F);
      cv::Mat w64;
      window.convertTo(w64, CV_64F);
      const cv::Point2d shift = cv::phaseCorrelate(qa, qb, w64);
      *shifts +=
          "(" + std::to_string(shift.x) + "," + std::to_string(shift.y) + ") ";
      worst = std::max(worst, cv::norm(shift));
    }
  }
  return worst;
}

// Six photos on the highlight pattern: every camera within 1 % of its
// distance, every rectified crop aligned with the true texture.
TEST(RegisterPhotos, RecoversCamerasAndRectifiesMaterial) {
  SyntheticScene scene = TestScene();
  scene.supersample = 2;  // antialiased texture for the image comparison
  const std::vector<SyntheticView> views = PatternViews(6);
  const std::string dir = TempDir("recovers");
  std::vector<std::string> files;
  for (size_t i = 0; i < views.size(); ++i) {
    files.push_back(
        WritePhoto(dir, "p" + std::to_string(i) + ".png", scene, views[i]));
  }
  const auto result = RegisterPhotos(files, OptionsFor(scene));
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  const Capture& capture = result->capture;
  ASSERT_EQ(capture.num_views(), 6);
  EXPECT_NEAR(capture.lighting.im_size_cm, 17 * 1024.0 / 1600, 1e-9);
  EXPECT_TRUE(torch::allclose(capture.lighting.light_power,
                              torch::full({3}, 1500.0, torch::kFloat64)));
  EXPECT_TRUE(
      torch::equal(capture.lighting.camera_pos, capture.lighting.light_pos));

  // Full resolution = the crop's size in one of the photos.
  const CameraModel truth_camera = SyntheticCameraModel(scene.camera);
  PlaneRegion crop;
  crop.side_cm = capture.lighting.im_size_cm;
  crop.z_cm = -scene.depth_cm;
  double smallest = 1e9, largest = 0;
  for (const SyntheticView& v : views) {
    const double side =
        RegionSideInPhotoPixels(truth_camera, SyntheticPose(scene, v), crop);
    smallest = std::min(smallest, side);
    largest = std::max(largest, side);
  }
  EXPECT_GE(capture.resolution(), 0.98 * smallest);
  EXPECT_LE(capture.resolution(), 1.02 * largest);

  const int res = int(capture.resolution());
  const cv::Mat truth = SyntheticMaterialCrop(scene, 1024.0 / 1600, res);
  cv::Mat truth_gray;
  cv::cvtColor(truth, truth_gray, cv::COLOR_BGR2GRAY);
  double worst_pct = 0, worst_shift = 0, worst_zncc = 1;
  for (int i = 0; i < 6; ++i) {
    const PhotoReport& r = result->reports[i];
    EXPECT_TRUE(r.used) << r.reason;
    EXPECT_EQ(r.index, i);
    EXPECT_EQ(r.tags_found, 16);
    EXPECT_LT(r.reprojection_px, 0.5);
    const cv::Vec3d c = views[i].camera_cm;
    const auto p = capture.lighting.camera_pos[i];
    const cv::Vec3d got(p[0].item<double>(), p[1].item<double>(),
                        p[2].item<double>());
    EXPECT_LT(cv::norm(got - c), 0.01 * cv::norm(c))
        << "view " << i << " got " << got << " want " << c;
    EXPECT_NEAR(r.camera_distance_cm, cv::norm(c), 0.01 * cv::norm(c));
    worst_pct = std::max(worst_pct, 100 * cv::norm(got - c) / cv::norm(c));
    EXPECT_NEAR(r.highlight_u, (c[0] / crop.side_cm) + 0.5, 0.01);
    EXPECT_NEAR(r.highlight_v, 0.5 - (c[1] / crop.side_cm), 0.01);

    // Rectification: shading (falloff, highlight, vignetting) changes the
    // brightness but not the geometry, so compare alignment and structure.
    const cv::Mat got_gray = TensorToGray(capture.images[i]);
    std::string shifts;
    const double shift = WorstQuadrantShift(got_gray, truth_gray, &shifts);
    EXPECT_LT(shift, 0.25) << "view " << i << " quadrant shifts " << shifts;
    const double zncc = Zncc(got_gray, truth_gray);
    EXPECT_GT(zncc, 0.9) << "view " << i;
    worst_shift = std::max(worst_shift, shift);
    worst_zncc = std::min(worst_zncc, zncc);
  }
  RecordProperty("worst_position_error_pct", std::to_string(worst_pct));
  RecordProperty("worst_quadrant_shift_px", std::to_string(worst_shift));
  RecordProperty("worst_zncc", std::to_string(worst_zncc));
  const auto json = nlohmann::json::parse(result->report_json);
  ASSERT_EQ(json["photos"].size(), 6u);
  EXPECT_EQ(json["photos"][3]["index"], 3);
  EXPECT_EQ(json["photos"][3]["tags_found"], 16);
  EXPECT_NEAR(json["camera"]["fx"].get<double>(), 1000, 10);
}

}  // namespace
}  // namespace mg
