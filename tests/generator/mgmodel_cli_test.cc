// The acceptance interface of mgmodel: info and generate --raw on a
// fixture, the raw output compared with the numpy reference.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include "tests/generator/fixtures.h"

namespace mg {
namespace {

using ::mg::testing::FreshDir;
using ::mg::testing::GetFixtures;
using ::mg::testing::Python;
using ::mg::testing::ReadBytes;
using ::mg::testing::Shell;

std::string Tool() { return std::string(MG_BINARY_DIR) + "/tools/mgmodel"; }

TEST(MgmodelCliTest, InfoAndGenerateRawMatchTheReference) {
  struct stat st {};
  ASSERT_EQ(stat(Tool().c_str(), &st), 0) << Tool() << " is missing";
  const auto& f = GetFixtures();
  const std::string dir = FreshDir("cli");
  ASSERT_EQ(Shell(Tool() + " info " + f.zip + " > " + dir + "/info.txt"), 0);
  EXPECT_NE(ReadBytes(dir + "/info.txt").find("resolution       32"),
            std::string::npos);
  const std::string latent = f.zip + "/latent_const_W+_256.pt";
  ASSERT_EQ(Shell(Tool() + " --threads 1 generate --model " + f.zip +
                  "/materialgan.pth --latent " + latent + " --out " + dir +
                  "/maps --raw " + dir + "/raw.f32 > /dev/null"),
            0);
  for (const char* name : {"dif.png", "nom.png", "rgh.png", "spe.png"}) {
    EXPECT_EQ(stat((dir + "/maps/" + name).c_str(), &st), 0) << name;
  }
  // Without --noise the noise maps are zero, in the reference too.
  ASSERT_EQ(Python(std::string(MG_SOURCE_DIR) +
                   "/tests/fixtures/reference_forward.py --model " + f.zip +
                   "/materialgan.pth --latent " + latent + " --out " + dir +
                   "/ref.f64"),
            0);
  std::string raw = ReadBytes(dir + "/raw.f32");
  ASSERT_EQ(raw.size(), 9u * 32 * 32 * 4);
  const torch::Tensor out =
      torch::from_blob(raw.data(), {9, 32, 32}, torch::kFloat32).clone();
  const torch::Tensor ref =
      mg::testing::ReadFloat64(dir + "/ref.f64", {9, 32, 32});
  EXPECT_LT(mg::testing::RelativeError(out, ref), 1e-4);
  // A bad latent is a clear error, exit status 1.
  EXPECT_NE(Shell(Tool() + " generate --model " + f.zip + " --latent " + f.vgg +
                  "/latent_avg_W+_256.pt --out " + dir + "/bad 2> /dev/null"),
            0);
}

}  // namespace
}  // namespace mg
