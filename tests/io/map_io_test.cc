// The public map PNGs (docs/model-format.md §3.4/§3.5), the float maps
// file and render files.
#include "core/io/map_io.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "tests/io/io_test_util.h"

namespace mg {
namespace {

using testing::ScratchDir;
using testing::WriteFile;
using torch::indexing::Slice;

// floor(255 * clip((t + 1) / 2)) in float32: the public exporter.
int Quantized(float t) {
  const float v = std::clamp((t + 1.0f) / 2.0f, 0.0f, 1.0f);
  return static_cast<int>(std::floor(v * 255.0f));
}

torch::Tensor RandomMaps(int64_t res, uint64_t seed) {
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  auto maps = torch::empty({1, 9, res, res}).uniform_(-1, 1, gen);
  maps.narrow(1, 3, 2).mul_(1.2);  // some normals past the unit disc
  return maps;
}

cv::Mat ReadRaw(const std::filesystem::path& p) {
  return cv::imread(p.string(), cv::IMREAD_UNCHANGED);
}

TEST(WriteMapPngs, FilesFollowThePublicEncoding) {
  const auto dir = ScratchDir();
  const int64_t res = 6;
  const auto maps = RandomMaps(res, 11);
  ASSERT_TRUE(WriteMapPngs(maps, dir.string()).ok());
  const cv::Mat dif = ReadRaw(dir / "dif.png"), spe = ReadRaw(dir / "spe.png");
  const cv::Mat rgh = ReadRaw(dir / "rgh.png"), nom = ReadRaw(dir / "nom.png");
  ASSERT_EQ(dif.type(), CV_8UC3);
  ASSERT_EQ(spe.type(), CV_8UC3);
  ASSERT_EQ(nom.type(), CV_8UC3);
  ASSERT_EQ(rgh.type(), CV_8UC1) << "rgh.png is single-channel gray";
  const auto m = maps[0];
  for (int i = 0; i < res; ++i) {
    for (int j = 0; j < res; ++j) {
      auto t = [&](int c) { return m[c][i][j].item<float>(); };
      for (int c = 0; c < 3; ++c) {  // file channel 2 - c holds RGB c
        EXPECT_EQ(dif.at<cv::Vec3b>(i, j)[2 - c], Quantized(t(c)));
        EXPECT_EQ(spe.at<cv::Vec3b>(i, j)[2 - c], Quantized(t(6 + c)));
      }
      EXPECT_EQ(rgh.at<uchar>(i, j), Quantized(t(5)));
      // Unit normal from clamped x,y with q = x^2 + y^2 clamped to [0,1].
      const double x = std::clamp<double>(t(3), -1, 1);
      const double y = std::clamp<double>(t(4), -1, 1);
      const double z = std::sqrt(1 - std::min(x * x + y * y, 1.0));
      const double len = std::sqrt(x * x + y * y + z * z);
      const double n[3] = {x / len, y / len, z / len};
      for (int c = 0; c < 3; ++c) {
        const double expected = std::floor(255 * (n[c] + 1) / 2);
        EXPECT_NEAR(nom.at<cv::Vec3b>(i, j)[2 - c], expected, 1)
            << "normal component " << c;
      }
    }
  }
}

TEST(WriteMapPngs, TexMosaicIsNomDifOverSpeRgh) {
  const auto dir = ScratchDir();
  const int res = 5;
  ASSERT_TRUE(WriteMapPngs(RandomMaps(res, 12), dir.string()).ok());
  const cv::Mat tex = ReadRaw(dir / "tex.png");
  ASSERT_EQ(tex.type(), CV_8UC3);
  ASSERT_EQ(tex.rows, 2 * res);
  ASSERT_EQ(tex.cols, 2 * res);
  auto same = [&](const cv::Mat& tile, int r0, int c0) {
    cv::Mat t3 = tile;
    if (tile.channels() == 1) cv::merge(std::vector<cv::Mat>(3, tile), t3);
    return cv::norm(tex(cv::Rect(c0, r0, res, res)), t3, cv::NORM_INF) == 0;
  };
  EXPECT_TRUE(same(ReadRaw(dir / "nom.png"), 0, 0));
  EXPECT_TRUE(same(ReadRaw(dir / "dif.png"), 0, res));
  EXPECT_TRUE(same(ReadRaw(dir / "spe.png"), res, 0));
  EXPECT_TRUE(same(ReadRaw(dir / "rgh.png"), res, res));
}

// Reading gives t = 2 k / 255 - 1 exactly for stored level k, and the
// normal as the renormalised (2 v - 1), x and y kept.
TEST(ReadMapPngs, DecodesStoredLevelsExactly) {
  const auto dir = ScratchDir();
  const int64_t res = 7;
  const auto maps = RandomMaps(res, 13);
  ASSERT_TRUE(WriteMapPngs(maps, dir.string()).ok());
  auto back = ReadMapPngs(dir.string());
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_EQ(back->sizes(), (std::vector<int64_t>{1, 9, res, res}));
  const cv::Mat nom = ReadRaw(dir / "nom.png");
  for (int i = 0; i < res; ++i) {
    for (int j = 0; j < res; ++j) {
      for (int c : {0, 1, 2, 5, 6, 7, 8}) {
        const int k = Quantized(maps[0][c][i][j].item<float>());
        EXPECT_EQ((*back)[0][c][i][j].item<float>(), 2 * (k / 255.0f) - 1)
            << "channel " << c;
      }
      double n[3], len2 = 0;
      for (int c = 0; c < 3; ++c) {
        n[c] = 2 * (nom.at<cv::Vec3b>(i, j)[2 - c] / 255.0) - 1;
        len2 += n[c] * n[c];
      }
      EXPECT_NEAR((*back)[0][3][i][j].item<float>(), n[0] / std::sqrt(len2),
                  1e-6);
      EXPECT_NEAR((*back)[0][4][i][j].item<float>(), n[1] / std::sqrt(len2),
                  1e-6);
    }
  }
  // Encoding is within one quantisation level of the original maps.
  const auto diff = (*back - maps.clamp(-1, 1)).abs();
  EXPECT_LE(diff.narrow(1, 0, 3).max().item<float>(), 2 / 255.0f + 1e-6f);
}

// Writing what was read reproduces the files within the truncation's drift:
// floor() can lose one level where 2 k / 255 - 1 is not exact in float32.
TEST(ReadMapPngs, RewriteStaysWithinOneLevel) {
  const auto dir = ScratchDir();
  const auto a = dir / "a", b = dir / "b";
  ASSERT_TRUE(WriteMapPngs(RandomMaps(8, 14), a.string()).ok());
  auto maps = ReadMapPngs(a.string());
  ASSERT_TRUE(maps.ok());
  ASSERT_TRUE(WriteMapPngs(*maps, b.string()).ok());
  for (const char* f : {"dif.png", "rgh.png", "spe.png", "nom.png"}) {
    cv::Mat x = ReadRaw(a / f), y = ReadRaw(b / f);
    EXPECT_LE(cv::norm(x, y, cv::NORM_INF), 1) << f;
  }
}

TEST(ReadMapPngs, ThreeChannelRoughnessIsAveraged) {
  const auto dir = ScratchDir();
  ASSERT_TRUE(WriteMapPngs(RandomMaps(4, 15), dir.string()).ok());
  cv::Mat rgh(4, 4, CV_8UC3, cv::Scalar(10, 20, 60));  // mean 30
  ASSERT_TRUE(cv::imwrite((dir / "rgh.png").string(), rgh));
  auto maps = ReadMapPngs(dir.string());
  ASSERT_TRUE(maps.ok());
  const float expected =
      2 * ((10 / 255.0f + 20 / 255.0f + 60 / 255.0f) / 3) - 1;
  EXPECT_NEAR((*maps)[0][5][1][2].item<float>(), expected, 1e-6);
}

TEST(ReadMapPngs, ResizesToTheRequestedResolution) {
  const auto dir = ScratchDir();
  // Constant maps stay constant under any normalised filter.
  auto maps = torch::full({1, 9, 8, 8}, 0.2f);
  maps.narrow(1, 3, 2).fill_(0);
  ASSERT_TRUE(WriteMapPngs(maps, dir.string()).ok());
  auto direct = ReadMapPngs(dir.string());
  ASSERT_TRUE(direct.ok());
  for (bool public_resize : {true, false}) {
    for (int64_t res : {4, 16}) {
      auto resized = ReadMapPngs(dir.string(), res, public_resize);
      ASSERT_TRUE(resized.ok()) << resized.status().ToString();
      ASSERT_EQ(resized->sizes(), (std::vector<int64_t>{1, 9, res, res}));
      const auto ref =
          (*direct).index({Slice(), Slice(), 0, 0}).view({1, 9, 1, 1});
      EXPECT_LT((*resized - ref).abs().max().item<float>(), 1e-5)
          << "res " << res << " public " << public_resize;
    }
  }
}

TEST(ReadMapPngs, ErrorsNameTheFile) {
  const auto dir = ScratchDir();
  ASSERT_TRUE(WriteMapPngs(RandomMaps(4, 16), dir.string()).ok());
  std::filesystem::remove(dir / "spe.png");
  auto missing = ReadMapPngs(dir.string());
  EXPECT_EQ(missing.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(missing.status().message().find("spe.png"), std::string::npos);

  ASSERT_TRUE(cv::imwrite((dir / "spe.png").string(),
                          cv::Mat(5, 5, CV_8UC3, cv::Scalar(1, 2, 3))));
  auto mismatch = ReadMapPngs(dir.string());
  EXPECT_EQ(mismatch.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(mismatch.status().message().find("spe.png"), std::string::npos);

  ASSERT_TRUE(cv::imwrite((dir / "dif.png").string(),
                          cv::Mat(4, 6, CV_8UC3, cv::Scalar(1, 2, 3))));
  auto oblong = ReadMapPngs(dir.string());
  EXPECT_EQ(oblong.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(oblong.status().message().find("square"), std::string::npos);

  ASSERT_TRUE(cv::imwrite((dir / "dif.png").string(),
                          cv::Mat(4, 4, CV_8UC1, cv::Scalar(1))));
  auto gray = ReadMapPngs(dir.string());
  EXPECT_EQ(gray.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(gray.status().message().find("dif.png"), std::string::npos);
}

TEST(MapsFloat, RoundTripIsBitExact) {
  const auto path = ScratchDir() / "maps.f32";
  const auto maps = RandomMaps(9, 17);
  ASSERT_TRUE(WriteMapsFloat(maps, path.string()).ok());
  auto back = ReadMapsFloat(path.string());
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_TRUE(torch::equal(*back, maps));
}

TEST(MapsFloat, CorruptFilesAreRejected) {
  const auto dir = ScratchDir();
  ASSERT_TRUE(
      WriteMapsFloat(RandomMaps(3, 18), (dir / "ok.f32").string()).ok());
  std::ifstream in(dir / "ok.f32", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  WriteFile(dir / "short.f32", bytes.substr(0, bytes.size() - 4));
  WriteFile(dir / "long.f32", bytes + "xx");
  WriteFile(dir / "magic.f32", "NOTMAPS!" + bytes.substr(8));
  for (const char* f : {"short.f32", "long.f32", "magic.f32"}) {
    auto r = ReadMapsFloat((dir / f).string());
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << f;
  }
  EXPECT_EQ(ReadMapsFloat((dir / "none.f32").string()).status().code(),
            StatusCode::kNotFound);
}

TEST(WriteRenders, NumberedFilesAndMosaic) {
  const auto dir = ScratchDir();
  auto renders = torch::rand({7, 3, 4, 4});
  ASSERT_TRUE(WriteRenders(renders, dir.string()).ok());
  for (int i = 0; i < 7; ++i) {
    char name[16];
    std::snprintf(name, sizeof(name), "%02d.png", i);
    EXPECT_TRUE(std::filesystem::exists(dir / name)) << name;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "07.png"));
  const cv::Mat all = ReadRaw(dir / "all.png");
  EXPECT_EQ(all.rows, 12);  // 7 views -> 3x3 grid, two tiles black
  EXPECT_EQ(all.cols, 12);
  EXPECT_EQ(cv::norm(all(cv::Rect(4, 0, 4, 4)), ReadRaw(dir / "01.png"),
                     cv::NORM_INF),
            0);
  EXPECT_EQ(cv::norm(all(cv::Rect(8, 8, 4, 4)), cv::NORM_INF), 0);
  ASSERT_TRUE(WriteRenders(renders, (dir / "deep").string(), true).ok());
  EXPECT_EQ(ReadRaw(dir / "deep" / "00.png").depth(), CV_16U);
}

}  // namespace
}  // namespace mg
