// Photos that cannot be used are dropped with a named reason; unreadable
// input and too few usable photos are errors.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "core/io/registration/register.h"
#include "tests/registration/synthetic_capture.h"

namespace mg {
namespace {

using ::testing::HasSubstr;
using testing::OptionsFor;
using testing::PatternViews;
using testing::TempDir;
using testing::TestScene;
using testing::WritePhoto;

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

// Four good photos interleaved with one of each failure: the good ones are
// renumbered 0..3 in input order, each bad one names its reason.
TEST(RegisterPhotos, DropsUnusablePhotosWithReasons) {
  const SyntheticScene scene = TestScene();
  const std::vector<SyntheticView> views = PatternViews(4);
  const std::string dir = TempDir("drops");
  std::vector<std::string> files;
  files.push_back(WritePhoto(dir, "good0.png", scene, views[0]));

  SyntheticScene covered = scene;  // a hand over five tags
  covered.hidden_tags = {0, 1, 2, 3, 4};
  files.push_back(WritePhoto(dir, "covered.png", covered, views[1]));
  files.push_back(WritePhoto(dir, "good1.png", scene, views[1]));

  SyntheticView shaky = views[2];
  shaky.blur_px = 3;
  files.push_back(WritePhoto(dir, "shaky.png", scene, shaky));
  files.push_back(WritePhoto(dir, "good2.png", scene, views[2]));

  SyntheticView aside = views[3];  // flash over the frame, not the material
  aside.camera_cm = cv::Vec3d(7.5, 0, 27);
  aside.target_cm = cv::Vec3d(0, 0, 0);
  files.push_back(WritePhoto(dir, "aside.png", scene, aside));

  const std::string blank = dir + "/blank.png";
  cv::imwrite(blank, cv::Mat(900, 1200, CV_8UC3, cv::Scalar::all(128)));
  files.push_back(blank);
  files.push_back(WritePhoto(dir, "good3.png", scene, views[3]));

  const auto result = RegisterPhotos(files, OptionsFor(scene));
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  ASSERT_EQ(result->capture.num_views(), 4);
  const auto& r = result->reports;
  ASSERT_EQ(r.size(), files.size());
  const std::vector<int> expected_index = {0, -1, 1, -1, 2, -1, -1, 3};
  for (size_t i = 0; i < r.size(); ++i) {
    EXPECT_EQ(r[i].file, files[i]);
    EXPECT_EQ(r[i].index, expected_index[i]) << files[i];
    EXPECT_EQ(r[i].used, expected_index[i] >= 0) << files[i] << r[i].reason;
  }
  EXPECT_THAT(r[1].reason, HasSubstr("tags missing: 11 of 16"));
  EXPECT_EQ(r[1].tags_found, 11);
  EXPECT_THAT(r[3].reason, HasSubstr("blur"));
  EXPECT_GT(r[3].blur_px, 2.0);
  EXPECT_LT(r[0].blur_px, 1.5);
  EXPECT_THAT(r[5].reason, HasSubstr("highlight outside the material"));
  EXPECT_GT(r[5].highlight_u, 1.0);
  EXPECT_THAT(r[6].reason, HasSubstr("tags missing: 0 of 16"));
  EXPECT_EQ(result->capture.names[3], "03.png");
}

// A photo from a different camera (stronger distortion) cannot share the
// calibration: its reprojection error exceeds the limit.
TEST(RegisterPhotos, DropsPhotoThatDisagreesWithTheCalibration) {
  const SyntheticScene scene = TestScene();
  const std::vector<SyntheticView> views = PatternViews(5);
  const std::string dir = TempDir("reprojection");
  std::vector<std::string> files;
  for (int i = 0; i < 4; ++i) {
    files.push_back(
        WritePhoto(dir, "p" + std::to_string(i) + ".png", scene, views[i]));
  }
  SyntheticScene other = scene;
  other.camera.k1 = -0.35;
  other.camera.focal_px = 800;
  files.push_back(WritePhoto(dir, "other.png", other, views[4]));
  RegistrationOptions options = OptionsFor(scene);
  options.max_reprojection_px = 1.0;
  const auto result = RegisterPhotos(files, options);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  EXPECT_EQ(result->capture.num_views(), 4);
  EXPECT_THAT(result->reports[4].reason, HasSubstr("reprojection error"));
  for (int i = 0; i < 4; ++i) EXPECT_LT(result->reports[i].reprojection_px, 1);
}

TEST(RegisterPhotos, WrongFrameIsTooFewWithReason) {
  SyntheticScene scene = TestScene();
  scene.first_tag_id = 20;
  const std::string dir = TempDir("wrong_ids");
  std::vector<std::string> files;
  for (int i = 0; i < 3; ++i) {
    files.push_back(WritePhoto(dir, "p" + std::to_string(i) + ".png", scene,
                               PatternViews(3)[i]));
  }
  const auto result = RegisterPhotos(files, OptionsFor(scene));
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(result.status().message(), HasSubstr("too few usable photos"));
  EXPECT_THAT(result.status().message(),
              HasSubstr("wrong tag ids: found tag36h11 ids 20,21"));
}

TEST(RegisterPhotos, TooFewPhotosIsAnError) {
  const SyntheticScene scene = TestScene();
  const std::string dir = TempDir("too_few");
  const std::vector<std::string> files = {
      WritePhoto(dir, "a.png", scene, PatternViews(2)[0]),
      WritePhoto(dir, "b.png", scene, PatternViews(2)[1])};
  const auto result = RegisterPhotos(files, OptionsFor(scene));
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(result.status().message(), HasSubstr("2 of 2, at least 3"));
}

TEST(RegisterPhotos, UnreadableFilesAreErrorsNamingTheFile) {
  const std::string dir = TempDir("unreadable");
  RegistrationOptions options;
  options.size_cm = 17;

  const std::string corrupt = dir + "/corrupt.png";
  WriteBytes(corrupt, std::string("\x89PNG\r\n\x1a\n", 8) + "not a png body");
  auto result = RegisterPhotos({corrupt}, options);
  EXPECT_EQ(result.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(result.status().message(), HasSubstr(corrupt));
  EXPECT_THAT(result.status().message(), HasSubstr("corrupt"));

  const std::string heic = dir + "/photo.heic";
  WriteBytes(heic, std::string("\0\0\0\x18"
                               "ftypheic\0\0\0\0mif1heic",
                               24));
  result = RegisterPhotos({heic}, options);
  EXPECT_EQ(result.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(result.status().message(), HasSubstr("HEIC"));

  const std::string text = dir + "/notes.txt";
  WriteBytes(text, "size 17 cm");
  result = RegisterPhotos({text}, options);
  EXPECT_THAT(result.status().message(), HasSubstr("not a PNG or JPEG"));

  result = RegisterPhotos({dir + "/missing.jpg"}, options);
  EXPECT_EQ(result.status().code(), StatusCode::kNotFound);
}

TEST(RegisterPhotos, RejectsImpossibleOptions) {
  RegistrationOptions options;
  EXPECT_THAT(RegisterPhotos({"x.png"}, options).status().message(),
              HasSubstr("size"));
  options.size_cm = 17;
  options.depth_cm = -1;
  EXPECT_THAT(RegisterPhotos({"x.png"}, options).status().message(),
              HasSubstr("depth"));
  options.depth_cm = 0;
  EXPECT_EQ(RegisterPhotos({}, options).status().code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace mg
