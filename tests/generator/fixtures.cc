#include "tests/generator/fixtures.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <mutex>
#include <sstream>

namespace mg::testing {
namespace {

// Set before any fixture is built, so Python() works while building them.
std::string& Root() {
  static std::string root;
  return root;
}

std::string Script(const std::string& name) {
  return std::string(MG_SOURCE_DIR) + "/tests/fixtures/" + name;
}

Fixtures Build() {
  Fixtures f;
  const std::string base = std::string(MG_BINARY_DIR) + "/test_tmp";
  Shell("mkdir -p " + base);
  std::string templ = base + "/generator_XXXXXX";
  f.root = mkdtemp(templ.data());
  Root() = f.root;
  f.zip = f.root + "/zip";
  f.legacy = f.root + "/legacy";
  f.vgg = f.root + "/vgg";
  const std::string small =
      " --resolution 32 --max-channels 32 --fmaps-base 512 --seed 7";
  const std::string make = Script("make_tiny_model.py");
  EXPECT_EQ(Python(make + " --out " + f.zip + small), 0);
  EXPECT_EQ(
      Python(make + " --out " + f.legacy + small + " --legacy --cuda-tag"), 0);
  EXPECT_EQ(Python(make + " --out " + f.vgg + " --seed 3 --vgg"), 0);
  return f;
}

}  // namespace

int Shell(const std::string& command) { return std::system(command.c_str()); }

const Fixtures& GetFixtures() {
  static std::once_flag once;
  static Fixtures fixtures;
  std::call_once(once, [] { fixtures = Build(); });
  return fixtures;
}

int Python(const std::string& args) {
  const Fixtures& f = GetFixtures();
  return Shell("/usr/bin/python3 " + args + " >>" + f.root +
               "/python.log 2>&1");
}

std::string FreshDir(const std::string& name) {
  const std::string dir = GetFixtures().root + "/" + name;
  Shell("rm -rf '" + dir + "' && mkdir -p '" + dir + "'");
  return dir;
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)),
                     std::istreambuf_iterator<char>());
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

torch::Tensor ReadFloat64(const std::string& path,
                          const std::vector<int64_t>& shape) {
  std::string bytes = ReadBytes(path);
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  EXPECT_EQ(bytes.size(), size_t(n) * 8) << path;
  if (bytes.size() != size_t(n) * 8)
    return torch::zeros(shape, torch::kFloat64);
  return torch::from_blob(bytes.data(), shape, torch::kFloat64).clone();
}

void WriteFloat64(const std::string& path, const torch::Tensor& t) {
  torch::Tensor c = t.to(torch::kFloat64).contiguous();
  WriteBytes(
      path, std::string(static_cast<const char*>(c.data_ptr()), c.numel() * 8));
}

double RelativeError(const torch::Tensor& a, const torch::Tensor& b) {
  torch::Tensor x = a.to(torch::kFloat64), y = b.to(torch::kFloat64);
  return (x - y).abs().max().item<double>() / y.abs().max().item<double>();
}

}  // namespace mg::testing
