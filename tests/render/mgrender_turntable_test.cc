// mgrender --envmap as the acceptance check runs it: map PNGs as the
// service writes them -> N distinct turntable frames, a contact sheet and
// a video; bad environment input fails with a message.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdlib>
#include <filesystem>
#include <opencv2/videoio.hpp>
#include <set>
#include <string>

#include "core/io/hdr_image_io.h"
#include "core/io/image_io.h"
#include "core/io/map_io.h"

namespace mg {
namespace {

namespace fs = std::filesystem;

const fs::path kTool = fs::path(MG_BINARY_DIR) / "tools" / "mgrender";

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::path(MG_BINARY_DIR) / "test_tmp" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

int RunTool(const std::string& args) {
  return std::system((kTool.string() + " " + args).c_str());
}

TEST(MgrenderTurntable, WritesDistinctFramesSheetAndVideo) {
  ASSERT_TRUE(fs::exists(kTool)) << kTool << " is missing";
  const fs::path dir = FreshDir("mgrender_turntable");
  auto gen = at::make_generator<at::CPUGeneratorImpl>(21);
  ASSERT_TRUE(WriteMapPngs(torch::rand({1, 9, 32, 32}, gen) * 1.6 - 0.8,
                           (dir / "maps").string())
                  .ok());
  const int frames = 8;
  const fs::path out = dir / "out";
  ASSERT_EQ(RunTool("--maps " + (dir / "maps").string() +
                    " --envmap default --turntable " + std::to_string(frames) +
                    " --out " + out.string() +
                    " --resolution 64 --samples 8 --threads 1 > /dev/null"),
            0);
  // OUT/*.png: exactly the frames, all different (the square turns).
  std::set<std::string> top;
  for (const auto& e : fs::directory_iterator(out)) {
    if (e.path().extension() == ".png") top.insert(e.path().filename());
  }
  ASSERT_EQ(top.size(), static_cast<size_t>(frames));
  std::vector<torch::Tensor> images;
  for (const std::string& name : top) {
    auto image = ReadImageRgb((out / name).string());
    ASSERT_TRUE(image.ok()) << image.status().ToString();
    ASSERT_EQ(image->sizes(), (torch::IntArrayRef{3, 64, 64}));
    images.push_back(*image);
  }
  for (size_t i = 0; i < images.size(); ++i) {
    for (size_t j = i + 1; j < images.size(); ++j) {
      EXPECT_GT((images[i] - images[j]).abs().mean().item<double>(), 1e-3)
          << "frames " << i << " and " << j << " are the same";
    }
  }
  for (int i = 0; i < frames; ++i) {
    char name[16];
    std::snprintf(name, sizeof(name), "%03d.png", i);
    EXPECT_TRUE(fs::exists(out / "turntable" / name)) << name;
  }
  auto sheet = ReadImageRgb((out / "contact_sheet.jpg").string());
  ASSERT_TRUE(sheet.ok());
  EXPECT_EQ(sheet->size(1), 3 * 64);  // 3x3 grid of 8 frames
  // Debian's OpenCV writes MP4 through FFmpeg; it reads back frame by frame.
  cv::VideoCapture video((out / "turntable.mp4").string());
  ASSERT_TRUE(video.isOpened());
  int decoded = 0;
  for (cv::Mat f; video.read(f); ++decoded) ASSERT_EQ(f.cols, 64);
  EXPECT_EQ(decoded, frames);
}

TEST(MgrenderTurntable, ExrStillsAndBadEnvironmentInput) {
  ASSERT_TRUE(fs::exists(kTool)) << kTool << " is missing";
  const fs::path dir = FreshDir("mgrender_envmap_input");
  ASSERT_TRUE(
      WriteMapPngs(torch::zeros({1, 9, 8, 8}), (dir / "maps").string()).ok());
  ASSERT_TRUE(
      WriteHdrImage((dir / "sky.hdr").string(), torch::full({3, 16, 32}, 4.0))
          .ok());
  const std::string base = "--maps " + (dir / "maps").string() + " --out " +
                           (dir / "out").string() +
                           " --resolution 16 --samples 4 --threads 1";
  ASSERT_EQ(RunTool(base + " --envmap " + (dir / "sky.hdr").string() +
                    " --format exr > /dev/null"),
            0);
  auto still = ReadHdrImage((dir / "out" / "relit.exr").string());
  ASSERT_TRUE(still.ok()) << still.status().ToString();
  // Linear output: a constant sky of 4 over grey maps goes above 1.
  EXPECT_GT(still->max().item<double>(), 1.0);
  EXPECT_NE(RunTool(base + " --envmap " + (dir / "missing.hdr").string() +
                    " 2> /dev/null"),
            0);
  EXPECT_NE(RunTool(base + " --envmap default --preset overhead 2> /dev/null"),
            0);
  EXPECT_NE(RunTool(base + " --format exr --preset overhead 2> /dev/null"), 0);
}

}  // namespace
}  // namespace mg
