// The tools' --device on a CPU-only build: --device cpu writes the very
// maps.f32 of a run without the flag (per-pixel, and MaterialGAN with a small
// random model), and a CUDA request is refused at start-up, within seconds,
// with a message naming CUDA, by mgrecon, mgbench, mgrender and mgserver.
#include <gtest/gtest.h>
#include <torch/cuda.h>

#include <fstream>
#include <iterator>

#include "tests/device/run_command.h"

namespace mg {
namespace {

using device_test::Ran;
using device_test::RunShell;
using device_test::Source;
using device_test::Tool;

// A start-up refusal, not a failure after loading anything.
constexpr double kStartUpSeconds = 10;

std::string Scratch(const std::string& name) {
  const std::string dir =
      std::string(MG_BINARY_DIR) + "/test_tmp/device_" + name;
  RunShell("rm -rf " + dir + " && mkdir -p " + dir);
  return dir;
}

std::string ReadAll(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

// mgrecon on the bundled sample with `args`, without and with --device cpu.
void ExpectSameMapsWithDeviceCpu(const std::string& name,
                                 const std::string& args) {
  const std::string dir = Scratch(name);
  const std::string base = Tool("tools/mgrecon") + " --capture " +
                           Source("samples/cards-blue") + " --refine 0 " +
                           "--threads 1 " + args;
  const Ran plain = RunShell(base + " --out " + dir + "/plain");
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  const Ran cpu = RunShell(base + " --device cpu --out " + dir + "/cpu");
  ASSERT_EQ(cpu.exit_code, 0) << cpu.output;
  const std::string a = ReadAll(dir + "/plain/maps.f32");
  ASSERT_FALSE(a.empty()) << "no maps.f32 in " << dir << "/plain";
  EXPECT_TRUE(a == ReadAll(dir + "/cpu/maps.f32"))
      << "--device cpu changed the maps";
}

TEST(DeviceCli, MgreconDeviceCpuWritesTheSameMapsPerPixel) {
  ExpectSameMapsWithDeviceCpu(
      "perpixel", "--method perpixel --iterations 8 --working-resolution 32");
}

TEST(DeviceCli, MgreconDeviceCpuWritesTheSameMapsWithMaterialGan) {
  const std::string model = Scratch("model");
  const Ran made =
      RunShell("/usr/bin/python3 " +
               Source("tests/fixtures/make_tiny_model.py") + " --out " + model +
               " --resolution 32 --max-channels 32 "
               "--fmaps-base 512 --seed 7");
  ASSERT_EQ(made.exit_code, 0) << made.output;
  ExpectSameMapsWithDeviceCpu("materialgan",
                              "--method materialgan --model " + model +
                                  " --iterations 6 --trial-iterations 3");
}

void ExpectCudaRefusedAtStartUp(const std::string& command) {
  const Ran r = RunShell("timeout 60 " + command);
  EXPECT_NE(r.exit_code, 0) << command << "\n" << r.output;
  EXPECT_NE(r.output.find("CUDA"), std::string::npos) << r.output;
  EXPECT_LT(r.seconds, kStartUpSeconds) << r.output;
}

TEST(DeviceCli, EveryToolRefusesCudaOnACpuOnlyBuildAtStartUp) {
  ASSERT_FALSE(torch::cuda::is_available())
      << "CI's LibTorch is CPU-only; this test checks that build";
  const std::string out = Scratch("refused");
  const std::string capture = Source("samples/cards-blue");
  for (const char* device : {"cuda", "cuda:1"}) {
    SCOPED_TRACE(device);
    const std::string d = std::string(" --device ") + device;
    ExpectCudaRefusedAtStartUp(Tool("tools/mgrecon") + " --capture " + capture +
                               " --method perpixel --out " + out + "/recon" +
                               d);
    ExpectCudaRefusedAtStartUp(Tool("bench/mgbench") + " --quick --out " + out +
                               "/bench" + d);
    ExpectCudaRefusedAtStartUp(
        Tool("tools/mgrender") + " --capture " + capture + " --maps " + out +
        "/none --envmap default --out " + out + "/render" + d);
    // Listening on a free port, the server would run until killed.
    ExpectCudaRefusedAtStartUp(Tool("server/mgserver") + " --data " + out +
                               "/server --listen 127.0.0.1:0 " +
                               "--metrics-listen off" + d);
  }
}

// GPU memory is priced only for a GPU server: on the CPU the flag would
// silently do nothing.
TEST(DeviceCli, ServerRefusesADeviceMemoryLimitWithoutAGpu) {
  const std::string out = Scratch("device-memory");
  const Ran r = RunShell("timeout 60 " + Tool("server/mgserver") + " --data " +
                         out + " --listen 127.0.0.1:0 --metrics-listen off " +
                         "--max-job-device-memory 1000000000");
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("--max-job-device-memory"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("--device cuda"), std::string::npos) << r.output;
  EXPECT_LT(r.seconds, kStartUpSeconds) << r.output;
}

}  // namespace
}  // namespace mg
