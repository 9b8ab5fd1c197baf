// Reading torch.save files: both containers, storages, dtypes, and every
// kind of broken or foreign file giving a clear error instead of a crash.
#include "core/engine/torch_file/torch_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/engine/torch_file/zip_archive.h"
#include "tests/generator/fixtures.h"

namespace mg::torch_file {
namespace {

using ::mg::testing::FreshDir;
using ::mg::testing::GetFixtures;
using ::mg::testing::Python;
using ::mg::testing::ReadBytes;
using ::mg::testing::WriteBytes;
using ::testing::HasSubstr;

TEST(TorchFileTest, ZipAndLegacyStateDictsHoldTheSameTensors) {
  const auto& f = GetFixtures();
  auto zip = LoadStateDict(f.zip + "/materialgan.pth");
  auto legacy = LoadStateDict(f.legacy + "/materialgan.pth");
  ASSERT_TRUE(zip.ok()) << zip.status().ToString();
  ASSERT_TRUE(legacy.ok()) << legacy.status().ToString();
  // 16 mapping keys, w_avg, const; block 0 has 6 + 4 keys, each later
  // block 7 + 6 + 4 (docs/model-format.md §1.3); the skip kernel. 131 at 256^2.
  EXPECT_EQ(zip->size(), 16u + 1 + 1 + 10 + 3 * 17 + 1);
  ASSERT_EQ(zip->size(), legacy->size());
  for (const auto& [key, t] : *zip) {
    ASSERT_TRUE(legacy->count(key)) << key;
    EXPECT_TRUE(torch::equal(t, legacy->at(key))) << key;
    EXPECT_EQ(t.scalar_type(), torch::kFloat32) << key;
  }
  EXPECT_EQ(zip->at("synthesis.layer0.weight").sizes().vec(),
            (std::vector<int64_t>{3, 3, 32, 32}));
  EXPECT_EQ(zip->at("synthesis.layer0.noise_strength").dim(), 0);
}

TEST(TorchFileTest, LatentsSavedWithRequiresGradAndCudaTagsLoad) {
  const auto& f = GetFixtures();
  for (const std::string& dir : {f.zip, f.legacy}) {
    auto w = LoadTensor(dir + "/latent_const_W+_256.pt");
    ASSERT_TRUE(w.ok()) << w.status().ToString();
    EXPECT_EQ(w->sizes().vec(), (std::vector<int64_t>{1, 8, 32}));
    EXPECT_TRUE(w->device().is_cpu());
    auto noise = LoadTensorList(dir + "/latent_const_N_256.pt");
    ASSERT_TRUE(noise.ok()) << noise.status().ToString();
    ASSERT_EQ(noise->size(), 7u);
    EXPECT_EQ(noise->back().sizes().vec(),
              (std::vector<int64_t>{1, 1, 32, 32}));
  }
  auto root = Load(f.legacy + "/latent_const_W+_256.pt");
  ASSERT_TRUE(root.ok());
  EXPECT_TRUE((*root)->requires_grad);
}

TEST(TorchFileTest, DtypesViewsAndNestedContainers) {
  const std::string dir = FreshDir("dtypes");
  for (const char* zip : {"True", "False"}) {
    const std::string path = dir + "/mixed_" + zip + ".pt";
    ASSERT_EQ(Python(std::string("-c \"import torch, collections;"
                                 "base = torch.arange(12, dtype=torch.float64);"
                                 "torch.save({'d': base.view(3, 4).t(), "
                                 "'l': torch.arange(5) * -3, 'v': base[2:5], "
                                 "'nest': [(torch.ones(2, dtype=torch.float16),"
                                 " 1.5, 'x', None, True)]}, '") +
                     path + "', _use_new_zipfile_serialization=" + zip + ")\""),
              0);
    auto root = Load(path);
    ASSERT_TRUE(root.ok()) << root.status().ToString();
    ASSERT_EQ((*root)->entries.size(), 4u);
    const torch::Tensor d = (*root)->entries[0].second->tensor;
    // base.view(3,4).t()[i][j] = 4 j + i: a transposed (strided) view.
    EXPECT_EQ(d.sizes().vec(), (std::vector<int64_t>{4, 3}));
    EXPECT_EQ(d[1][2].item<double>(), 9.0);
    const torch::Tensor l = (*root)->entries[1].second->tensor;
    EXPECT_EQ(l.scalar_type(), torch::kInt64);
    EXPECT_EQ(l[4].item<int64_t>(), -12);
    const torch::Tensor v = (*root)->entries[2].second->tensor;
    EXPECT_EQ(v[0].item<double>(), 2.0);  // storage offset 2
    const auto& tuple = (*root)->entries[3].second->items[0];
    ASSERT_EQ(tuple->items.size(), 5u);
    EXPECT_EQ(tuple->items[0]->tensor.scalar_type(), torch::kFloat16);
    EXPECT_EQ(tuple->items[1]->real, 1.5);
    EXPECT_EQ(tuple->items[2]->text, "x");
    EXPECT_TRUE(tuple->items[3]->is(Value::Kind::kNone));
    EXPECT_TRUE(tuple->items[4]->boolean);
  }
}

TEST(TorchFileTest, EveryTruncationOfZipAndLegacyFilesIsAnError) {
  const auto& f = GetFixtures();
  const std::string dir = FreshDir("truncated");
  for (const std::string& src : {f.zip + "/latent_const_N_256.pt",
                                 f.legacy + "/latent_const_N_256.pt"}) {
    const std::string bytes = ReadBytes(src);
    // Cut at many points, including inside headers, pickle and data.
    for (size_t cut = 0; cut < bytes.size(); cut += 97) {
      const std::string path = dir + "/cut.pt";
      WriteBytes(path, bytes.substr(0, cut));
      auto result = LoadTensorList(path);
      EXPECT_FALSE(result.ok()) << src << " cut at " << cut;
      if (!result.ok()) {
        EXPECT_THAT(result.status().message(), HasSubstr(path));
      }
    }
  }
}

TEST(TorchFileTest, ForeignFilesAreRejectedByName) {
  const std::string dir = FreshDir("foreign");
  WriteBytes(dir + "/text.pth", "this is not a checkpoint\n");
  auto text = LoadStateDict(dir + "/text.pth");
  ASSERT_FALSE(text.ok());
  EXPECT_THAT(text.status().message(), HasSubstr("not a torch.save file"));

  WriteBytes(dir + "/empty.pth", "");
  EXPECT_FALSE(LoadStateDict(dir + "/empty.pth").ok());

  auto missing = LoadStateDict(dir + "/absent.pth");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);

  // A plain zip without data.pkl.
  ASSERT_EQ(Python("-c \"import zipfile; z = zipfile.ZipFile('" + dir +
                   "/plain.zip', 'w'); z.writestr('a.txt', 'hi'); z.close()\""),
            0);
  auto plain = LoadStateDict(dir + "/plain.zip");
  ASSERT_FALSE(plain.ok());
  EXPECT_THAT(plain.status().message(), HasSubstr("data.pkl"));

  // A pickle naming an arbitrary callable is refused, not executed.
  ASSERT_EQ(Python("-c \"import pickle, fractions, zipfile;"
                   "z = zipfile.ZipFile('" +
                   dir +
                   "/evil.pt', 'w');"
                   "z.writestr('evil/data.pkl',"
                   " pickle.dumps(fractions.Fraction(1, 3), 2));"
                   "z.close()\""),
            0);
  auto evil = Load(dir + "/evil.pt");
  ASSERT_FALSE(evil.ok());
  EXPECT_THAT(evil.status().message(), HasSubstr("unsupported global"));

  // A state dict file that holds a list.
  auto list = LoadStateDict(GetFixtures().zip + "/latent_const_N_256.pt");
  ASSERT_FALSE(list.ok());
  EXPECT_THAT(list.status().message(), HasSubstr("expected a state dict"));
}

TEST(TorchFileTest, CorruptZipBytesAreDetected) {
  const auto& f = GetFixtures();
  const std::string dir = FreshDir("corrupt");
  const std::string src = f.zip + "/materialgan.pth";
  std::string bytes = ReadBytes(src);
  auto zip = ZipArchive::Open(src);
  ASSERT_TRUE(zip.ok());
  const ZipMember* data = (*zip)->Find("materialgan/data/0");
  ASSERT_NE(data, nullptr);
  std::string flipped = bytes;
  flipped[data->data_offset + 3] ^= 0x40;
  WriteBytes(dir + "/flipped.pth", flipped);
  auto result = LoadStateDict(dir + "/flipped.pth");
  ASSERT_FALSE(result.ok());
  EXPECT_THAT(result.status().message(), HasSubstr("CRC-32 mismatch"));

  // Damage the central directory signature.
  std::string broken = bytes;
  const size_t cd = broken.rfind(std::string("PK\x01\x02", 4));
  ASSERT_NE(cd, std::string::npos);
  broken[cd + 1] = 'X';
  WriteBytes(dir + "/broken.pth", broken);
  auto b = LoadStateDict(dir + "/broken.pth");
  ASSERT_FALSE(b.ok());
  EXPECT_THAT(b.status().message(), HasSubstr("central directory"));
}

TEST(TorchFileTest, Crc32MatchesTheStandardCheckValue) {
  // The CRC-32 "check" value of the ASCII digits 1..9.
  EXPECT_EQ(Crc32Update(0, "123456789", 9), 0xCBF43926u);
}

}  // namespace
}  // namespace mg::torch_file
