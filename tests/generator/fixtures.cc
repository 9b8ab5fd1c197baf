#include "tests/generator/fixtures.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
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

// The model directories are shared by every test process (ctest runs each
// test alone): built once into a private directory, then renamed into place;
// a changed make_tiny_model.py (kept as the stamp) rebuilds them.
std::string SharedModels() {
  const std::string base = std::string(MG_BINARY_DIR) + "/test_tmp";
  const std::string dir = base + "/generator_models";
  const std::string make = Script("make_tiny_model.py");
  const std::string stamp = ReadBytes(make);
  if (ReadBytes(dir + "/stamp") == stamp) return dir;
  std::string templ = base + "/generator_models_XXXXXX";
  const std::string tmp = mkdtemp(templ.data());
  const std::string small =
      " --resolution 32 --max-channels 32 --fmaps-base 512 --seed 7";
  EXPECT_EQ(Python(make + " --out " + tmp + "/zip" + small), 0);
  EXPECT_EQ(Python(make + " --out " + tmp + "/legacy" + small +
                   " --legacy --cuda-tag"),
            0);
  EXPECT_EQ(Python(make + " --out " + tmp + "/vgg --seed 3 --vgg"), 0);
  WriteBytes(tmp + "/stamp", stamp);
  if (ReadBytes(dir + "/stamp") == stamp) {  // built meanwhile elsewhere
    Shell("rm -rf '" + tmp + "'");
    return dir;
  }
  Shell("rm -rf '" + dir + "'");
  // If another process won the race, its identical copy stays.
  if (std::rename(tmp.c_str(), dir.c_str()) != 0) Shell("rm -rf '" + tmp + "'");
  return dir;
}

Fixtures Build() {
  Fixtures f;
  const std::string base = std::string(MG_BINARY_DIR) + "/test_tmp";
  Shell("mkdir -p " + base);
  std::string templ = base + "/generator_XXXXXX";
  f.root = mkdtemp(templ.data());
  Root() = f.root;
  const std::string models = SharedModels();
  f.zip = models + "/zip";
  f.legacy = models + "/legacy";
  f.vgg = models + "/vgg";
  return f;
}

}  // namespace

int Shell(const std::string& command) { return std::system(command.c_str()); }

const Fixtures& GetFixtures() {
  static std::once_flag once;
  static Fixtures fixtures;
  // Removes this process's scratch directory at exit.
  struct Scratch {
    ~Scratch() {
      if (!Root().empty()) Shell("rm -rf '" + Root() + "'");
    }
  };
  Root();  // constructed first, so it outlives `scratch`
  static Scratch scratch;
  std::call_once(once, [] { fixtures = Build(); });
  return fixtures;
}

int Python(const std::string& args) {
  if (Root().empty()) GetFixtures();
  return Shell("/usr/bin/python3 " + args + " >>" + Root() +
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
