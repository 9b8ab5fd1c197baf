// End to end, as the acceptance check runs it: map PNGs and a capture
// folder holding only calibration files -> mgrender -> 16-bit renders,
// compared with the independent float64 reference renderer.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "core/io/capture_io.h"
#include "core/io/image_io.h"
#include "core/io/map_io.h"
#include "tests/render/reference_client.h"

namespace mg {
namespace {

namespace fs = std::filesystem;

TEST(Mgrender, MatchesReferenceOnMapPngs) {
  const fs::path tool = fs::path(MG_BINARY_DIR) / "tools" / "mgrender";
  ASSERT_TRUE(fs::exists(tool)) << tool << " is missing";
  ASSERT_TRUE(testing::HaveNumpy()) << "numpy is not installed";
  const fs::path dir = fs::path(MG_BINARY_DIR) / "test_tmp" / "mgrender";
  fs::remove_all(dir);
  fs::create_directories(dir / "capture");
  auto gen = at::make_generator<at::CPUGeneratorImpl>(99);
  const int64_t res = 32;
  ASSERT_TRUE(WriteMapPngs(torch::rand({1, 9, res, res}, gen) * 2 - 1,
                           (dir / "maps").string())
                  .ok());
  std::ofstream(dir / "capture" / "camera_pos.txt")
      << "1.0125,0.2928,16.7058\n-2.0886,1.4366,18.7918\n0,0,9\n";
  std::ofstream(dir / "capture" / "light_pos.txt")
      << "1.0125,0.2928,16.7058\n-2.0886,1.4366,18.7918\n4,-3,12\n";
  std::ofstream(dir / "capture" / "image_size.txt") << "6.8480\n";
  std::ofstream(dir / "capture" / "light_power.txt") << "1500,1200,900\n";

  const std::string cmd = tool.string() + " --maps " + (dir / "maps").string() +
                          " --capture " + (dir / "capture").string() +
                          " --out " + (dir / "out").string() +
                          " --format png16 --threads 1 > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;

  auto maps = ReadMapPngs((dir / "maps").string());
  auto lighting = LoadLighting((dir / "capture").string());
  ASSERT_TRUE(maps.ok() && lighting.ok());
  const auto ref = testing::ReferenceRender(*maps, *lighting, "mgrender")[0];
  for (int64_t v = 0; v < 3; ++v) {
    char name[16];
    std::snprintf(name, sizeof(name), "%02lld.png", static_cast<long long>(v));
    auto image = ReadImageRgb((dir / "out" / name).string());
    ASSERT_TRUE(image.ok()) << image.status().ToString();
    ASSERT_EQ(image->size(-1), res);
    const double err =
        (image->to(torch::kFloat64) - ref[v]).abs().max().item<double>();
    EXPECT_LT(err, 3e-4) << name;  // 16-bit quantisation is 7.6e-6
  }
  EXPECT_TRUE(fs::exists(dir / "out" / "all.png"));
}

TEST(Mgrender, PresetNeedsNoCaptureAndBadInputFails) {
  const fs::path tool = fs::path(MG_BINARY_DIR) / "tools" / "mgrender";
  ASSERT_TRUE(fs::exists(tool)) << tool << " is missing";
  const fs::path dir = fs::path(MG_BINARY_DIR) / "test_tmp" / "mgrender_preset";
  fs::remove_all(dir);
  ASSERT_TRUE(
      WriteMapPngs(torch::zeros({1, 9, 8, 8}), (dir / "maps").string()).ok());
  const std::string base = tool.string() + " --maps " +
                           (dir / "maps").string() + " --out " +
                           (dir / "out").string();
  ASSERT_EQ(std::system((base + " --preset grid3x3 > /dev/null").c_str()), 0);
  for (int v = 0; v < 9; ++v) {
    EXPECT_TRUE(fs::exists(dir / "out" / ("0" + std::to_string(v) + ".png")));
  }
  auto all = ReadImageRgb((dir / "out" / "all.png").string());
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->size(1), 24);  // 3x3 mosaic of 8^2 renders
  // Neither a capture nor a preset, or a missing map file: exit status 1.
  EXPECT_NE(std::system((base + " 2> /dev/null").c_str()), 0);
  fs::remove(dir / "maps" / "rgh.png");
  EXPECT_NE(std::system((base + " --preset overhead 2> /dev/null").c_str()), 0);
}

}  // namespace
}  // namespace mg
