// Radiance .hdr and OpenEXR files through OpenCV, and the environment
// sources of relit renders (a file or the built-in studio).
#include "core/io/hdr_image_io.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/engine/environment_map.h"
#include "core/io/environment_io.h"
#include "core/io/image_io.h"
#include "tests/io/io_test_util.h"

namespace mg {
namespace {

// Positive HDR values over four decades, RGB distinct.
torch::Tensor HdrImage() {
  auto gen = at::make_generator<at::CPUGeneratorImpl>(3);
  return torch::pow(10.0, torch::rand({3, 8, 16}, gen) * 4 - 2);
}

TEST(HdrImageIo, RadianceHdrRoundTrip) {
  const auto path = (testing::ScratchDir() / "env.hdr").string();
  const auto image = HdrImage();
  ASSERT_TRUE(WriteHdrImage(path, image).ok());
  auto read = ReadHdrImage(path);
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  ASSERT_EQ(read->sizes(), image.sizes());
  // RGBE keeps an 8-bit mantissa per channel under the largest channel's
  // exponent: relative to that channel the error is below 2^-7.
  const auto scale = std::get<0>(image.max(0, true));
  // (Swapped channels would miss by far more.)
  EXPECT_LT(((*read - image).abs() / scale).max().item<double>(), 1.0 / 128);
}

TEST(HdrImageIo, OpenExrRoundTrip) {
  const auto path = (testing::ScratchDir() / "env.exr").string();
  const auto image = HdrImage();
  ASSERT_TRUE(WriteHdrImage(path, image).ok());
  auto read = ReadHdrImage(path);
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_LT(((*read - image).abs() / image).max().item<double>(), 1e-3);
}

TEST(HdrImageIo, RefusesOtherFormatsAndNonEquirectangularMaps) {
  const auto dir = testing::ScratchDir();
  ASSERT_TRUE(
      WritePng((dir / "ldr.png").string(), torch::rand({3, 8, 16})).ok());
  auto png = ReadHdrImage((dir / "ldr.png").string());
  ASSERT_FALSE(png.ok());
  EXPECT_NE(png.status().message().find("ldr.png"), std::string::npos);
  EXPECT_FALSE(ReadHdrImage((dir / "missing.hdr").string()).ok());
  ASSERT_TRUE(
      WriteHdrImage((dir / "square.hdr").string(), torch::ones({3, 16, 16}))
          .ok());
  auto square = LoadEnvironmentRadiance((dir / "square.hdr").string());
  ASSERT_FALSE(square.ok());
  EXPECT_NE(square.status().message().find("twice as wide"), std::string::npos);
}

TEST(EnvironmentIo, DefaultIsTheStudio) {
  auto studio = LoadEnvironmentRadiance("default");
  ASSERT_TRUE(studio.ok());
  auto env = EnvironmentMap::FromRadiance(*studio);
  ASSERT_TRUE(env.ok()) << env.status().ToString();
  // Lit from above: a material facing up receives about pi (a white
  // diffuse renders near 1), one facing down only the floor's glow.
  auto e = env->Irradiance(
      torch::tensor({0.0, 0.0, 0.0, 0.0, 1.0, -1.0}).view({3, 2}));
  EXPECT_GT(e[1][0].item<double>(), 2.0);
  EXPECT_LT(e[1][0].item<double>(), 5.0);
  EXPECT_LT(e[1][1].item<double>(), 0.5);
}

}  // namespace
}  // namespace mg
