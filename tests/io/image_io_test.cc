// Photo reading (8/16-bit PNG, JPEG with EXIF orientation, HEIC refused)
// and PNG writing with the public quantisation.
#include "core/io/image_io.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "tests/io/io_test_util.h"

namespace mg {
namespace {

using testing::ScratchDir;
using testing::WriteFile;

TEST(ReadImageRgb, EightBitPngValuesAsStoredInRgbOrder) {
  const auto dir = ScratchDir();
  cv::Mat bgr(2, 3, CV_8UC3);
  for (int i = 0; i < 6; ++i) {
    bgr.at<cv::Vec3b>(i / 3, i % 3) = cv::Vec3b(i, 100 + i, 250 - i);
  }
  ASSERT_TRUE(cv::imwrite((dir / "a.png").string(), bgr));
  auto image = ReadImageRgb((dir / "a.png").string());
  ASSERT_TRUE(image.ok()) << image.status().ToString();
  ASSERT_EQ(image->sizes(), (std::vector<int64_t>{3, 2, 3}));
  for (int i = 0; i < 6; ++i) {
    const auto px = (*image).index({torch::indexing::Slice(), i / 3, i % 3});
    EXPECT_FLOAT_EQ(px[0].item<float>(), (250 - i) / 255.0f);  // R
    EXPECT_FLOAT_EQ(px[1].item<float>(), (100 + i) / 255.0f);  // G
    EXPECT_FLOAT_EQ(px[2].item<float>(), i / 255.0f);          // B
  }
}

TEST(ReadImageRgb, SixteenBitPngKeepsFullPrecision) {
  const auto dir = ScratchDir();
  cv::Mat bgr(1, 2, CV_16UC3);
  bgr.at<cv::Vec3w>(0, 0) = cv::Vec3w(1, 40000, 65535);
  bgr.at<cv::Vec3w>(0, 1) = cv::Vec3w(0, 12345, 257);
  ASSERT_TRUE(cv::imwrite((dir / "a.png").string(), bgr));
  auto image = ReadImageRgb((dir / "a.png").string());
  ASSERT_TRUE(image.ok()) << image.status().ToString();
  EXPECT_FLOAT_EQ((*image)[0][0][0].item<float>(), 65535 / 65535.0f);
  EXPECT_FLOAT_EQ((*image)[1][0][0].item<float>(), 40000 / 65535.0f);
  EXPECT_FLOAT_EQ((*image)[2][0][0].item<float>(), 1 / 65535.0f);
  EXPECT_FLOAT_EQ((*image)[1][0][1].item<float>(), 12345 / 65535.0f);
}

TEST(ReadImageRgb, GrayscaleBecomesThreeEqualChannels) {
  const auto dir = ScratchDir();
  cv::Mat gray(2, 2, CV_8UC1, cv::Scalar(77));
  ASSERT_TRUE(cv::imwrite((dir / "g.png").string(), gray));
  auto image = ReadImageRgb((dir / "g.png").string());
  ASSERT_TRUE(image.ok());
  ASSERT_EQ(image->size(0), 3);
  EXPECT_TRUE(torch::all(*image == 77 / 255.0f).item<bool>());
}

// A JPEG whose EXIF says "rotate 90 degrees clockwise" (orientation 6).
std::vector<uchar> JpegWithOrientation6(const cv::Mat& bgr) {
  std::vector<uchar> jpeg;
  cv::imencode(".jpg", bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, 100});
  // APP1: "Exif\0\0", little-endian TIFF header, one IFD entry 0x0112.
  const std::vector<uchar> exif = {
      'E',  'x',  'i', 'f', 0, 0, 'I', 'I', 0x2A, 0, 8, 0, 0, 0,  // header
      1,    0,                                                    // 1 entry
      0x12, 0x01, 3,   0,   1, 0, 0,   0,   6,    0, 0, 0,        // SHORT 6
      0,    0,    0,   0};                                        // no next
  const size_t length = exif.size() + 2;
  std::vector<uchar> segment = {0xFF, 0xE1, static_cast<uchar>(length >> 8),
                                static_cast<uchar>(length & 0xFF)};
  segment.insert(segment.end(), exif.begin(), exif.end());
  jpeg.insert(jpeg.begin() + 2, segment.begin(), segment.end());  // after SOI
  return jpeg;
}

TEST(ReadImageRgb, JpegHonoursExifOrientation) {
  const auto dir = ScratchDir();
  // 32 wide, 16 high: left half red, right half blue.
  cv::Mat bgr(16, 32, CV_8UC3, cv::Scalar(255, 0, 0));
  bgr(cv::Rect(0, 0, 16, 16)).setTo(cv::Scalar(0, 0, 255));
  const auto jpeg = JpegWithOrientation6(bgr);
  WriteFile(dir / "rot.jpg", std::string(jpeg.begin(), jpeg.end()));
  auto image = ReadImageRgb((dir / "rot.jpg").string());
  ASSERT_TRUE(image.ok()) << image.status().ToString();
  // Turned clockwise: 16 wide, 32 high, the red left half now on top.
  ASSERT_EQ(image->sizes(), (std::vector<int64_t>{3, 32, 16}));
  EXPECT_GT((*image)[0][4][8].item<float>(), 0.9f);  // red on top
  EXPECT_LT((*image)[2][4][8].item<float>(), 0.1f);
  EXPECT_GT((*image)[2][27][8].item<float>(), 0.9f);  // blue below
  EXPECT_LT((*image)[0][27][8].item<float>(), 0.1f);
}

TEST(ReadImageRgb, HeicIsRefusedWithAnExplanation) {
  const auto dir = ScratchDir();
  WriteFile(dir / "IMG_0001.HEIC", "anything");
  // An iPhone photo renamed to .png is recognised by its ftyp box.
  WriteFile(dir / "renamed.png", std::string("\0\0\0\x18"
                                             "ftypheic\0\0\0\0mif1heic",
                                             24));
  for (const char* name : {"IMG_0001.HEIC", "renamed.png"}) {
    auto image = ReadImageRgb((dir / name).string());
    ASSERT_FALSE(image.ok()) << name;
    EXPECT_EQ(image.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(image.status().message().find("HEIC"), std::string::npos);
    EXPECT_NE(image.status().message().find(name), std::string::npos);
  }
}

TEST(ReadImageRgb, MissingAndCorruptFilesNameThePath) {
  const auto dir = ScratchDir();
  auto missing = ReadImageRgb((dir / "nope.png").string());
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
  EXPECT_NE(missing.status().message().find("nope.png"), std::string::npos);
  WriteFile(dir / "junk.png", "this is not a png");
  auto junk = ReadImageRgb((dir / "junk.png").string());
  EXPECT_EQ(junk.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(junk.status().message().find("junk.png"), std::string::npos);
}

// floor(255 * clip(v, 0, 1)) in float32, as numpy does with float32 arrays.
TEST(WritePng, EightBitUsesThePublicTruncation) {
  const auto dir = ScratchDir();
  const std::vector<float> values = {-0.5f,    0.0f, 0.5f, 128 / 255.0f,
                                     0.99999f, 1.0f, 3.0f, 0.0039f};
  const auto n = static_cast<int64_t>(values.size());
  auto image = torch::tensor(values).view({1, 1, n}).expand({3, 1, n}).clone();
  image[1].mul_(0.5);  // G differs from R so the channel order shows
  ASSERT_TRUE(WritePng((dir / "q.png").string(), image).ok());
  const cv::Mat mat =
      cv::imread((dir / "q.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(mat.type(), CV_8UC3);
  for (int64_t i = 0; i < n; ++i) {
    const float r = values[i], g = values[i] * 0.5f;
    const auto q = [](float v) {
      return static_cast<int>(std::floor(std::clamp(v, 0.0f, 1.0f) * 255.0f));
    };
    EXPECT_EQ(mat.at<cv::Vec3b>(0, i)[2], q(r)) << "value " << r;  // R last
    EXPECT_EQ(mat.at<cv::Vec3b>(0, i)[1], q(g)) << "value " << g;
  }
}

TEST(WritePng, SixteenBitRoundsAndReadsBack) {
  const auto dir = ScratchDir();
  auto gen = at::make_generator<at::CPUGeneratorImpl>(3);
  const auto image = torch::rand({3, 4, 5}, gen);
  ASSERT_TRUE(WritePng((dir / "d.png").string(), image, PngDepth::k16).ok());
  auto back = ReadImageRgb((dir / "d.png").string());
  ASSERT_TRUE(back.ok());
  EXPECT_LE((*back - image).abs().max().item<float>(), 0.5f / 65535 + 1e-7f);
}

TEST(WritePng, GrayscaleAndBadInput) {
  const auto dir = ScratchDir();
  ASSERT_TRUE(
      WritePng((dir / "g.png").string(), torch::full({1, 2, 2}, 0.5)).ok());
  const cv::Mat mat =
      cv::imread((dir / "g.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(mat.channels(), 1);
  EXPECT_EQ(mat.at<uchar>(0, 0), 127);
  EXPECT_FALSE(
      WritePng((dir / "x.png").string(), torch::zeros({2, 2, 2})).ok());
  auto nan = torch::zeros({3, 1, 1});
  nan[0][0][0] = std::nanf("");
  const Status s = WritePng((dir / "n.png").string(), nan);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("non-finite"), std::string::npos);
}

}  // namespace
}  // namespace mg
