// Capture folders (text files) and the public capture JSON, with every
// validation error naming the file and the field or line.
#include "core/io/capture_io.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>
#include <functional>
#include <opencv2/imgcodecs.hpp>

#include "tests/io/io_test_util.h"

namespace mg {
namespace {

namespace fs = std::filesystem;
using testing::ScratchDir;
using testing::WriteFile;

void WritePhoto(const fs::path& path, int w, int h, int seed) {
  cv::Mat bgr(h, w, CV_8UC3);
  cv::randu(bgr, cv::Scalar::all(seed), cv::Scalar::all(255));
  ASSERT_TRUE(cv::imwrite(path.string(), bgr));
}

// A valid 3-view folder with 4x4 photos.
void MakeTextCapture(const fs::path& dir) {
  fs::create_directories(dir);
  for (int i = 0; i < 3; ++i) {
    WritePhoto(dir / ("0" + std::to_string(i) + ".png"), 4, 4, i);
  }
  WriteFile(dir / "camera_pos.txt", "1.0,0.5,16\n-2,1,17.25\n0,0,20\n");
  WriteFile(dir / "light_pos.txt", "1.0,0.5,16\n-2,1,17.25\n3,0,21\n");
  WriteFile(dir / "image_size.txt", "6.848\n");
  WriteFile(dir / "light_power.txt", "1500,1400,1300\n");
}

TEST(LoadCapture, TextFolderLoads) {
  const auto dir = ScratchDir();
  MakeTextCapture(dir);
  EXPECT_TRUE(IsRegisteredCapture(dir.string()));
  auto capture = LoadCapture(dir.string());
  ASSERT_TRUE(capture.ok()) << capture.status().ToString();
  EXPECT_EQ(capture->images.sizes(), (std::vector<int64_t>{3, 3, 4, 4}));
  EXPECT_EQ(capture->names,
            (std::vector<std::string>{"00.png", "01.png", "02.png"}));
  const Lighting& l = capture->lighting;
  EXPECT_DOUBLE_EQ(l.im_size_cm, 6.848);
  EXPECT_DOUBLE_EQ(l.camera_pos[1][2].item<double>(), 17.25);
  EXPECT_DOUBLE_EQ(l.light_pos[2][0].item<double>(), 3);
  EXPECT_DOUBLE_EQ(l.light_power[2].item<double>(), 1300);
  EXPECT_EQ(l.camera_pos.dtype(), torch::kFloat64);
}

TEST(LoadCapture, CalibrationOnlyFolder) {
  const auto dir = ScratchDir();
  MakeTextCapture(dir);
  for (int i = 0; i < 3; ++i)
    fs::remove(dir / ("0" + std::to_string(i) + ".png"));
  CaptureLoadOptions options;
  options.load_images = false;
  auto capture = LoadCapture(dir.string(), options);
  ASSERT_TRUE(capture.ok()) << capture.status().ToString();
  EXPECT_EQ(capture->lighting.num_views(), 3);
  EXPECT_FALSE(capture->images.defined());
  EXPECT_TRUE(LoadLighting(dir.string(), 3).ok());
  auto wrong = LoadLighting(dir.string(), 4);
  EXPECT_EQ(wrong.status().code(), StatusCode::kInvalidArgument);
  // With photos required, their absence is the error.
  auto need = LoadCapture(dir.string());
  EXPECT_NE(need.status().message().find("0 photos"), std::string::npos)
      << need.status().ToString();
}

struct BadCase {
  std::string name;
  std::function<void(const fs::path&)> damage;
  std::vector<std::string> expected;  // substrings of the message
};

class TextCaptureErrors : public ::testing::TestWithParam<BadCase> {};

TEST_P(TextCaptureErrors, AreInvalidArgumentsNamingTheCulprit) {
  const auto dir = ScratchDir() / GetParam().name;
  fs::create_directories(dir);
  MakeTextCapture(dir);
  GetParam().damage(dir);
  auto capture = LoadCapture(dir.string());
  ASSERT_FALSE(capture.ok());
  EXPECT_EQ(capture.status().code(), StatusCode::kInvalidArgument)
      << capture.status().ToString();
  for (const auto& s : GetParam().expected) {
    EXPECT_NE(capture.status().message().find(s), std::string::npos)
        << "'" << s << "' not in: " << capture.status().message();
  }
}

auto Text(const char* file, const char* text) {
  return [=](const fs::path& d) { WriteFile(d / file, text); };
}
auto Remove(const char* file) {
  return [=](const fs::path& d) { fs::remove(d / file); };
}
auto Photo(const char* file, int w, int h) {
  return [=](const fs::path& d) { WritePhoto(d / file, w, h, 9); };
}

INSTANTIATE_TEST_SUITE_P(
    Cases, TextCaptureErrors,
    ::testing::Values(
        BadCase{"CountsDisagree",
                Text("camera_pos.txt", "1,1,10\n2,2,10\n"),
                {"camera_pos.txt has 2 rows", "light_pos.txt has 3"}},
        BadCase{"ExtraPhoto",
                Photo("03.png", 4, 4),
                {"4 photos", "camera_pos.txt has 3 rows"}},
        BadCase{
            "GapInPhotos", Remove("01.png"), {"photo 1 is missing", "02.png"}},
        BadCase{"NonSquarePhoto",
                Photo("02.png", 5, 4),
                {"02.png", "5x4", "square"}},
        BadCase{"MismatchedPhoto",
                Photo("01.png", 6, 6),
                {"01.png is 6x6", "00.png is 4x4"}},
        BadCase{
            "DuplicatePhoto", Photo("00.jpg", 4, 4), {"two photos for view 0"}},
        BadCase{"HeicPhoto",
                [](const fs::path& d) {
                  fs::remove(d / "01.png");
                  WriteFile(d / "01.heic", "x");
                },
                {"01.heic", "HEIC"}},
        BadCase{"NanPosition",
                Text("camera_pos.txt", "1,1,10\n1,nan,10\n0,0,9\n"),
                {"camera_pos.txt line 2", "not finite"}},
        BadCase{"InfPosition",
                Text("light_pos.txt", "1,1,10\n1,1,10\n0,0,inf\n"),
                {"light_pos.txt line 3", "not finite"}},
        BadCase{"CameraOnSurface",
                Text("camera_pos.txt", "1,1,0\n1,1,10\n0,0,9\n"),
                {"camera_pos.txt line 1", "camera at or below"}},
        BadCase{"LightBelowSurface",
                Text("light_pos.txt", "1,1,10\n\n1,1,10\n0,0,-3\n"),
                {"light_pos.txt line 4", "light at or below", "-3"}},
        BadCase{"ZeroPower",
                Text("light_power.txt", "1500,0,1500\n"),
                {"light_power.txt", "positive", "channel G"}},
        BadCase{"NegativePower",
                Text("light_power.txt", "-1\n"),
                {"light_power.txt", "positive"}},
        BadCase{"TwoPowerRows",
                Text("light_power.txt", "1,1,1\n2,2,2\n"),
                {"light_power.txt", "2 rows"}},
        BadCase{"MissingSize",
                Remove("image_size.txt"),
                {"image_size.txt is missing"}},
        BadCase{"MissingPower",
                Remove("light_power.txt"),
                {"light_power.txt is missing"}},
        BadCase{"MissingLights",
                Remove("light_pos.txt"),
                {"light_pos.txt is missing"}},
        BadCase{"MissingCameras",
                Remove("camera_pos.txt"),
                {"camera_pos.txt is missing"}},
        BadCase{"UnparsableNumber",
                Text("camera_pos.txt", "1,1,10\n1.0x,1,10\n0,0,9\n"),
                {"camera_pos.txt line 2", "'1.0x' is not a number"}},
        BadCase{"TwoNumbersInARow",
                Text("light_pos.txt", "1,1,10\n1,1\n0,0,9\n"),
                {"light_pos.txt line 2", "expected 3 numbers"}},
        BadCase{"EmptyFile",
                Text("camera_pos.txt", "\n"),
                {"camera_pos.txt holds no numbers"}},
        BadCase{"UnparsableSize",
                Text("image_size.txt", "abc\n"),
                {"image_size.txt line 1", "'abc' is not a number"}},
        BadCase{"ZeroSize",
                Text("image_size.txt", "0\n"),
                {"image_size.txt", "positive length"}},
        BadCase{"TwoSizes",
                Text("image_size.txt", "5 6\n"),
                {"image_size.txt", "one number"}}),
    [](const auto& info) { return info.param.name; });

TEST(LoadCapture, MissingFolderIsNotFound) {
  auto capture = LoadCapture((ScratchDir() / "nothing").string());
  EXPECT_EQ(capture.status().code(), StatusCode::kNotFound);
}

// The public JSON (docs/model-format.md §6.3): idx selects rows and photo
// names in target_dir.
std::string PublicJson(const std::string& extra = "") {
  return R"({"_comment": "in cm uint", "target_dir": "target",
             "im_size": 10.88, "idx": [0, 2],)" +
         extra + R"(
             "camera_pos": [[1, 2, 15], [0, 0, 16], [-1, -2, 17]],
             "light_pos": [[1, 2, 15], [0, 0, 16], [-1, -2, 17]],
             "light_pow": [1500, 1500, 1500]})";
}

void MakeJsonCapture(const fs::path& dir, const std::string& json) {
  fs::create_directories(dir / "target");
  for (int i : {0, 2}) {
    WritePhoto(dir / "target" / ("0" + std::to_string(i) + ".png"), 4, 4, i);
  }
  WriteFile(dir / "optim_latent_256.json", json);
}

TEST(LoadCapture, PublicJsonLoads) {
  const auto dir = ScratchDir();
  MakeJsonCapture(dir, PublicJson());
  for (const auto& path : {dir / "optim_latent_256.json", dir}) {
    auto capture = LoadCapture(path.string());
    ASSERT_TRUE(capture.ok()) << capture.status().ToString();
    EXPECT_EQ(capture->images.size(0), 2);
    EXPECT_EQ(capture->names, (std::vector<std::string>{"00.png", "02.png"}));
    EXPECT_DOUBLE_EQ(capture->lighting.camera_pos[1][2].item<double>(), 17);
    EXPECT_DOUBLE_EQ(capture->lighting.im_size_cm, 10.88);
  }
}

TEST(LoadCapture, PublicJsonErrorsNameTheField) {
  const auto dir = ScratchDir();
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {"{not json", {"optim_latent_256.json", "invalid JSON"}},
      {R"({"camera_pos": [[0,0,1]], "light_pos": [[0,0,1]]})",
       {"'im_size' is missing"}},
      {R"({"im_size": "ten", "camera_pos": [[0,0,1]], "light_pos": [[0,0,1]]})",
       {"'im_size'", "expected a number"}},
      {R"({"im_size": 5, "camera_pos": [[0,0]], "light_pos": [[0,0,1]]})",
       {"'camera_pos'[0]", "expected 3 numbers"}},
      {R"({"im_size": 5, "camera_pos": [[0,0,1]], "light_pos": [[0,0,0]]})",
       {"'light_pos'[0]", "light at or below"}},
      {R"({"im_size": 5, "camera_pos": [[0,0,1],[0,0,2]], "light_pos": [[0,0,1]]})",
       {"'camera_pos' has 2 rows", "'light_pos' has 1"}},
      {R"({"im_size": 5, "idx": [3], "camera_pos": [[0,0,1]], "light_pos": [[0,0,1]]})",
       {"'idx'[0]", "outside camera_pos"}},
      {R"({"im_size": 5, "idx": [0.5], "camera_pos": [[0,0,1]], "light_pos": [[0,0,1]]})",
       {"'idx'[0]", "integer"}},
      {R"({"im_size": 5, "light_pow": [1,0,1], "camera_pos": [[0,0,1]], "light_pos": [[0,0,1]]})",
       {"'light_pow'", "positive"}},
      {R"({"im_size": 5, "idx": [1], "camera_pos": [[0,0,1],[0,0,2]], "light_pos": [[0,0,1],[0,0,2]]})",
       {"'target_dir'", "01.png is missing"}},
  };
  for (const auto& [json, expected] : cases) {
    MakeJsonCapture(dir, json);
    auto capture = LoadCapture((dir / "optim_latent_256.json").string());
    ASSERT_FALSE(capture.ok()) << json;
    EXPECT_EQ(capture.status().code(), StatusCode::kInvalidArgument) << json;
    for (const auto& s : expected) {
      EXPECT_NE(capture.status().message().find(s), std::string::npos)
          << "'" << s << "' not in: " << capture.status().message();
    }
  }
}

TEST(WriteCapture, RoundTripsPositionsExactly) {
  const auto dir = ScratchDir();
  MakeTextCapture(dir / "in");
  auto capture = LoadCapture((dir / "in").string());
  ASSERT_TRUE(capture.ok());
  capture->lighting.camera_pos[0][0] = 0.1 + 0.2;  // not a short decimal
  ASSERT_TRUE(WriteCapture(*capture, (dir / "out").string()).ok());
  auto back = LoadCapture((dir / "out").string());
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_TRUE(
      torch::equal(back->lighting.camera_pos, capture->lighting.camera_pos));
  EXPECT_TRUE(
      torch::equal(back->lighting.light_pos, capture->lighting.light_pos));
  EXPECT_TRUE(
      torch::equal(back->lighting.light_power, capture->lighting.light_power));
  EXPECT_EQ(back->lighting.im_size_cm, capture->lighting.im_size_cm);
  // 8-bit photos read as k/255 are written back as the same levels.
  EXPECT_TRUE(torch::equal(back->images, capture->images));
}

TEST(LoadCapture, BundledSampleCapture) {
  const auto dir = fs::path(MG_SOURCE_DIR) / "samples" / "cards-blue";
  auto capture = LoadCapture(dir.string());
  ASSERT_TRUE(capture.ok()) << capture.status().ToString();
  EXPECT_EQ(capture->num_views(), 7);
  EXPECT_EQ(capture->resolution(), 512);
  EXPECT_GT(capture->images.std().item<float>(), 0.01);
  EXPECT_TRUE(torch::equal(capture->lighting.camera_pos,
                           capture->lighting.light_pos));  // collocated flash
}

}  // namespace
}  // namespace mg
