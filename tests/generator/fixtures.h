// Test fixtures for the generator tests: model directories written once per
// test binary by tests/fixtures/make_tiny_model.py, plus raw-file helpers.
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

namespace mg::testing {

struct Fixtures {
  std::string root;    // this process's scratch dir (FreshDir, logs)
  std::string zip;     // 32^2, channels 32,32,32,16, w_dim 32, zip container
  std::string legacy;  // same weights, legacy container, cuda:0 storages
  std::string vgg;     // 32^2, 64 channels, with vgg19.pth and vgg_conv.pt
};

// Builds the fixtures on first use; fails the calling test if Python fails.
const Fixtures& GetFixtures();

// Runs a shell command, returning its exit status.
int Shell(const std::string& command);

// `/usr/bin/python3 <args>` with stdout/stderr to <root>/python.log.
int Python(const std::string& args);

// A fresh empty directory under the fixture root.
std::string FreshDir(const std::string& name);

torch::Tensor ReadFloat64(const std::string& path,
                          const std::vector<int64_t>& shape);
void WriteFloat64(const std::string& path, const torch::Tensor& t);
std::string ReadBytes(const std::string& path);
void WriteBytes(const std::string& path, const std::string& bytes);

// max |a - b| / max |b|.
double RelativeError(const torch::Tensor& a, const torch::Tensor& b);

}  // namespace mg::testing
