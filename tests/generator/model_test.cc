// Model directories: what is found, manifest sizes and hashes, latent
// checks, and both VGG-19 conventions against a torch reference.
#include "core/engine/model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdio>

#include "core/engine/sha256.h"
#include "core/engine/torch_file/torch_file.h"
#include "tests/generator/fixtures.h"

namespace mg {
namespace {

using ::mg::testing::FreshDir;
using ::mg::testing::GetFixtures;
using ::mg::testing::Python;
using ::mg::testing::ReadBytes;
using ::mg::testing::ReadFloat64;
using ::mg::testing::RelativeError;
using ::mg::testing::Shell;
using ::testing::HasSubstr;

TEST(Sha256Test, KnownAnswers) {
  EXPECT_EQ(Sha256Hex(""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  // 1,000,000 x 'a' crosses many block boundaries (FIPS 180-2 example).
  EXPECT_EQ(Sha256Hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(ModelTest, DirectoryLoadsEverythingWithManifest) {
  const auto& f = GetFixtures();
  auto model = LoadModel(f.vgg);
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  std::vector<std::string> roles;
  for (const auto& e : model->manifest) roles.push_back(e.role);
  EXPECT_EQ(roles, (std::vector<std::string>{
                       "generator", "latent_avg", "latent_const_w",
                       "latent_const_noise", "vgg19", "vgg_conv (unused)"}));
  for (const auto& e : model->manifest) {
    EXPECT_EQ(e.bytes, int64_t(ReadBytes(e.path).size())) << e.path;
    // Compare with the system's sha256sum.
    const std::string out = f.root + "/sha.txt";
    ASSERT_EQ(Shell("sha256sum '" + e.path + "' > " + out), 0);
    EXPECT_EQ(ReadBytes(out).substr(0, 64), e.sha256) << e.path;
  }
  EXPECT_EQ(model->generator_sha256, model->manifest[0].sha256);
  EXPECT_TRUE(model->has_specular_start());
  ASSERT_TRUE(model->vgg);
  EXPECT_EQ(model->vgg->convention(), VggConvention::kTorchvision);
  // latent_avg is w_avg repeated in the fixture, so both means agree.
  EXPECT_TRUE(
      torch::allclose(model->MeanLatent(), model->generator->MeanLatent()));
  EXPECT_EQ(model->latent_const_noise.size(), 7u);
}

TEST(ModelTest, PthFileLoadsTheGeneratorAlone) {
  auto model = LoadModel(GetFixtures().zip + "/materialgan.pth");
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  EXPECT_EQ(model->manifest.size(), 1u);
  EXPECT_FALSE(model->latent_avg.defined());
  EXPECT_FALSE(model->has_specular_start());
  EXPECT_EQ(model->MeanLatent().sizes().vec(),
            (std::vector<int64_t>{1, 8, 32}));
}

TEST(ModelTest, MissingGeneratorAndMismatchedLatentsAreErrors) {
  const std::string empty = FreshDir("empty_model");
  auto none = LoadModel(empty);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(none.status().message(), HasSubstr("materialgan.pth"));

  // A 32-channel generator with the 64-channel fixture's latents.
  const auto& f = GetFixtures();
  const std::string mixed = FreshDir("mixed_model");
  ASSERT_EQ(Shell("cp " + f.zip + "/materialgan.pth " + f.vgg +
                  "/latent_avg_W+_256.pt " + mixed),
            0);
  auto bad = LoadModel(mixed);
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(bad.status().message(),
              HasSubstr("latent_avg_W+_256.pt: W+ latent has shape [1, 8, 64], "
                        "the generator expects [1, 8, 32]"));
}

TEST(VggTest, BothConventionsMatchATorchReference) {
  const auto& f = GetFixtures();
  const std::string dir = FreshDir("vgg_reference");
  torch::manual_seed(2);
  const torch::Tensor x = torch::rand({2, 3, 32, 32}, torch::kFloat64);
  mg::testing::WriteFloat64(dir + "/x.f64", x);
  // The reference runs the public recipes with torch.nn.functional
  // (docs/model-format.md §5).
  const std::string script =
      "import sys, torch, torch.nn.functional as F\n"
      "x = torch.from_numpy(__import__('numpy').fromfile(sys.argv[1]))"
      ".view(2, 3, 32, 32).float()\n"
      "for name, conv in (('vgg19.pth', 'tv'), ('vgg_conv.pt', 'old')):\n"
      "  sd = torch.load(sys.argv[2] + '/' + name)\n"
      "  keys = sorted({k.rsplit('.', 1)[0] for k in sd},"
      " key=lambda k: int(k.split('.')[1]) if conv == 'tv' else k)\n"
      "  if conv == 'tv':\n"
      "    h = (x - torch.tensor([0.485, 0.456, 0.406]).view(1, 3, 1, 1))"
      " / torch.tensor([0.229, 0.224, 0.255]).view(1, 3, 1, 1)\n"
      "  else:\n"
      "    h = (x - torch.tensor([0.48501961, 0.45795686, 0.40760392])"
      ".view(1, 3, 1, 1)) * 255\n"
      "  out = []\n"
      "  for i, k in enumerate(keys):\n"
      "    h = F.relu(F.conv2d(h, sd[k + '.weight'], sd[k + '.bias'], "
      "padding=1))\n"
      "    if i in (0, 1, 5, 9): out.append(h.flatten())\n"
      "    if i in (1, 3, 7): h = F.avg_pool2d(h, 2) if conv == 'tv'"
      " else F.max_pool2d(h, 2)\n"
      "  torch.cat(out).double().numpy().tofile(sys.argv[1] + '.' + conv)\n";
  mg::testing::WriteBytes(dir + "/ref.py", script);
  ASSERT_EQ(Python(dir + "/ref.py " + dir + "/x.f64 " + f.vgg), 0);
  const int64_t n = 2 * (64 * 1024 + 64 * 1024 + 256 * 64 + 512 * 16);
  for (const auto& [file, conv] :
       {std::pair<std::string, VggConvention>{"vgg19.pth",
                                              VggConvention::kTorchvision},
        {"vgg_conv.pt", VggConvention::kVggConv}}) {
    auto state = torch_file::LoadStateDict(f.vgg + "/" + file);
    ASSERT_TRUE(state.ok());
    auto vgg = Vgg19Features::FromStateDict(*state, conv);
    ASSERT_TRUE(vgg.ok()) << vgg.status().ToString();
    torch::NoGradGuard no_grad;
    const auto features = (*vgg)->Extract(x.to(torch::kFloat32));
    ASSERT_EQ(features.size(), 4u);
    EXPECT_EQ(features[2].sizes().vec(), (std::vector<int64_t>{2, 256, 8, 8}));
    EXPECT_EQ(features[3].sizes().vec(), (std::vector<int64_t>{2, 512, 4, 4}));
    std::vector<torch::Tensor> flat;
    for (const auto& t : features) flat.push_back(t.flatten());
    const std::string suffix =
        conv == VggConvention::kTorchvision ? ".tv" : ".old";
    EXPECT_LT(RelativeError(torch::cat(flat),
                            ReadFloat64(dir + "/x.f64" + suffix, {n})),
              1e-4)
        << file;
  }
}

TEST(VggTest, WrongConventionNamesTheMissingKey) {
  auto state = torch_file::LoadStateDict(GetFixtures().vgg + "/vgg_conv.pt");
  ASSERT_TRUE(state.ok());
  auto vgg = Vgg19Features::FromStateDict(*state, VggConvention::kTorchvision);
  ASSERT_FALSE(vgg.ok());
  EXPECT_THAT(vgg.status().message(),
              HasSubstr("missing key 'features.0.weight' (expected shape "
                        "[64, 3, 3, 3])"));
}

}  // namespace
}  // namespace mg
