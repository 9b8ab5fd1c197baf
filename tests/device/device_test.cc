// The device option's plumbing on a CPU-only build: names parsed and CUDA
// refused with a message naming it, a model moved to its device, host draws
// for every device, and the check that every engine tensor factory takes the
// job's options (check_engine_factories.py).
#include "core/engine/device.h"

#include <gtest/gtest.h>
#include <torch/cuda.h>
#include <torch/torch.h>

#include <fstream>

#include "core/engine/model.h"
#include "core/engine/stylegan2/random_weights.h"
#include "tests/device/run_command.h"

namespace mg {
namespace {

using device_test::RunShell;
using device_test::Source;

TEST(ParseDevice, TakesCpuAndRefusesWhatThisBuildCannotReach) {
  ASSERT_TRUE(ParseDevice("cpu").ok());
  EXPECT_TRUE(ParseDevice("cpu")->is_cpu());
  for (const char* bad : {"gpu", "tpu", "cuda:x", ""}) {
    auto d = ParseDevice(bad);
    ASSERT_FALSE(d.ok()) << bad;
    EXPECT_EQ(d.status().code(), StatusCode::kInvalidArgument) << bad;
    EXPECT_NE(d.status().message().find("expected cpu, cuda or cuda:N"),
              std::string::npos)
        << d.status().message();
  }
  if (torch::cuda::is_available()) {  // a CUDA build on a GPU machine
    EXPECT_TRUE(ParseDevice("cuda:0").ok());
    EXPECT_EQ(DevicesFor("cuda")->size(), torch::cuda::device_count());
    return;
  }
  // CI's LibTorch has no CUDA: every CUDA name is refused, naming CUDA.
  for (const char* cuda : {"cuda", "cuda:0", "cuda:3"}) {
    auto d = ParseDevice(cuda);
    ASSERT_FALSE(d.ok()) << cuda;
    EXPECT_EQ(d.status().code(), StatusCode::kFailedPrecondition);
    EXPECT_NE(d.status().message().find("CUDA"), std::string::npos)
        << d.status().message();
    EXPECT_FALSE(DevicesFor(cuda).ok());
  }
  auto all = DevicesFor("cpu");
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 1u);
  EXPECT_TRUE(all->front().is_cpu());
}

TEST(HostRandn, DrawsWhatTheCpuGeneratorDraws) {
  torch::manual_seed(5);
  auto a = HostRandn({2, 3}, torch::TensorOptions(torch::kFloat32));
  torch::manual_seed(5);
  auto b = torch::randn({2, 3});
  EXPECT_TRUE(torch::equal(a, b));
}

TEST(ModelOn, TheDeviceItIsOnSharesItsWeights) {
  stylegan2::RandomGeneratorConfig cfg;
  cfg.resolution = 32;
  cfg.max_channels = 32;
  cfg.mapping_layers = 2;
  Model m;
  m.generator =
      stylegan2::Generator::FromStateDict(stylegan2::RandomStateDict(cfg))
          .value();
  EXPECT_TRUE(m.device().is_cpu());
  const Model same = m.On(torch::kCPU);
  EXPECT_EQ(same.generator.get(), m.generator.get());
}

// The repository passes; a copy with one factory call without options,
// one from_blob left on the host, fails naming each.
TEST(EngineFactories, EveryTensorIsCreatedWithTheJobsOptions) {
  const std::string check =
      "/usr/bin/python3 " + Source("tests/device/check_engine_factories.py");
  const auto clean = RunShell(check + " " + Source(""));
  EXPECT_EQ(clean.exit_code, 0) << clean.output;

  const std::string copy = std::string(MG_BINARY_DIR) + "/test_tmp/factories";
  ASSERT_EQ(RunShell("rm -rf " + copy + " && mkdir -p " + copy +
                     "/core/engine && cp -r " + Source("core/engine") + " " +
                     copy + "/core/")
                .exit_code,
            0);
  std::ofstream(copy + "/core/engine/broken.cc")
      << "#include <torch/torch.h>\n"
         "torch::Tensor A() { return torch::zeros({3}); }\n"
         "torch::Tensor B(float* p) {\n"
         "  return torch::from_blob(p, {3}).clone();\n"
         "}\n"
         "// torch::ones({2}) in a comment is not a call\n"
         "torch::Tensor C(torch::TensorOptions opts) {\n"
         "  return torch::ones({2}, opts);\n"
         "}\n";
  const auto broken = RunShell(check + " " + copy);
  EXPECT_EQ(broken.exit_code, 1) << broken.output;
  EXPECT_NE(broken.output.find("core/engine/broken.cc:2: torch::zeros("),
            std::string::npos)
      << broken.output;
  EXPECT_NE(broken.output.find("core/engine/broken.cc:4: torch::from_blob("),
            std::string::npos)
      << broken.output;
  EXPECT_EQ(broken.output.find("broken.cc:6"), std::string::npos)
      << broken.output;
  EXPECT_EQ(broken.output.find("broken.cc:8"), std::string::npos)
      << broken.output;
  RunShell("rm -rf " + copy);
}

}  // namespace
}  // namespace mg
