// Input formats: JPEG, 16-bit PNG and EXIF-rotated photos register like
// 8-bit PNGs.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>

#include "core/io/registration/photo_io.h"
#include "core/io/registration/register.h"
#include "tests/registration/synthetic_capture.h"

namespace mg {
namespace {

using testing::OptionsFor;
using testing::PatternViews;
using testing::TempDir;
using testing::TestScene;

// A JPEG whose pixels are stored rotated 90 degrees counter-clockwise with
// EXIF orientation 6 ("rotate 90 clockwise to display").
void WriteExifRotatedJpeg(const std::string& path, const cv::Mat& upright) {
  cv::Mat stored;
  cv::rotate(upright, stored, cv::ROTATE_90_COUNTERCLOCKWISE);
  std::vector<uchar> jpeg;
  cv::imencode(".jpg", stored, jpeg, {cv::IMWRITE_JPEG_QUALITY, 95});
  // APP1: "Exif\0\0", big-endian TIFF header, one IFD entry 0x0112 = 6.
  const unsigned char app1[] = {0xFF, 0xE1, 0x00, 0x22, 'E',  'x', 'i', 'f', 0,
                                0,    'M',  'M',  0,    0x2A, 0,   0,   0,   8,
                                0,    1,    0x01, 0x12, 0,    3,   0,   0,   0,
                                1,    0,    6,    0,    0,    0,   0,   0,   0};
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(jpeg.data()), 2);  // SOI
  out.write(reinterpret_cast<const char*>(app1), sizeof(app1));
  out.write(reinterpret_cast<const char*>(jpeg.data()) + 2, jpeg.size() - 2);
}

TEST(PhotoIo, HonoursExifOrientation) {
  const std::string dir = TempDir("exif");
  cv::Mat upright(90, 120, CV_8UC3, cv::Scalar::all(0));
  upright(cv::Rect(0, 0, 30, 20)).setTo(cv::Scalar::all(255));  // top-left
  const std::string path = dir + "/rotated.jpg";
  WriteExifRotatedJpeg(path, upright);
  const auto photo = ReadPhoto(path);
  ASSERT_TRUE(photo.ok()) << photo.status().ToString();
  ASSERT_EQ(photo->size(), upright.size());
  EXPECT_GT(photo->at<cv::Vec3b>(5, 5)[0], 200);
  EXPECT_LT(photo->at<cv::Vec3b>(85, 115)[0], 50);
}

TEST(RegisterPhotos, AcceptsJpeg16BitPngAndExifRotation) {
  const SyntheticScene scene = TestScene();
  const std::vector<SyntheticView> views = PatternViews(3);
  const std::string dir = TempDir("formats");
  std::vector<std::string> files = {dir + "/a.jpg", dir + "/b.png",
                                    dir + "/c.jpg"};
  cv::Mat photo8, photo16;
  RenderSyntheticPhoto(scene, views[0]).convertTo(photo8, CV_8U, 255.0);
  cv::imwrite(files[0], photo8, {cv::IMWRITE_JPEG_QUALITY, 92});
  RenderSyntheticPhoto(scene, views[1]).convertTo(photo16, CV_16U, 65535.0);
  cv::imwrite(files[1], photo16);
  RenderSyntheticPhoto(scene, views[2]).convertTo(photo8, CV_8U, 255.0);
  WriteExifRotatedJpeg(files[2], photo8);

  const auto result = RegisterPhotos(files, OptionsFor(scene));
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  EXPECT_EQ(result->capture.num_views(), 3);
  for (int i = 0; i < 3; ++i) {
    const auto p = result->capture.lighting.camera_pos[i];
    const cv::Vec3d got(p[0].item<double>(), p[1].item<double>(),
                        p[2].item<double>());
    EXPECT_LT(cv::norm(got - views[i].camera_cm),
              0.01 * cv::norm(views[i].camera_cm))
        << files[i];
  }
}

}  // namespace
}  // namespace mg
