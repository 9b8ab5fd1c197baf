// Admission by cost (server/jobs/admission.h): caps name the option and
// the flag; the memory estimate (core/engine/cost_model.h) is never below
// the peak a fresh process really reaches (tools/mgcost); the default
// memory share follows RLIMIT_AS.
#include "server/jobs/admission.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "server/util/error_reason.h"
#include "tests/service/harness.h"

namespace mg::server {
namespace {

namespace fs = std::filesystem;

pb::JobOptions PerPixel(int resolution) {
  return mg::testing::PerPixel(10, resolution);
}

TEST(Admission, NoTimeBudgetRunsUnderTheDefaultAndNeverPastTheCap) {
  AdmissionLimits limits;
  pb::JobOptions o;
  EXPECT_EQ(EffectiveTimeBudget(o, limits), 0) << "neither default nor cap";
  limits.limit_time_budget_s = 600;
  EXPECT_EQ(EffectiveTimeBudget(o, limits), 600) << "0 slipped past the cap";
  limits.default_time_budget_s = 120;
  EXPECT_EQ(EffectiveTimeBudget(o, limits), 120);
  o.set_time_budget_s(300);
  EXPECT_EQ(EffectiveTimeBudget(o, limits), 300) << "asked beats default";
  o.set_time_budget_s(900);
  EXPECT_EQ(EffectiveTimeBudget(o, limits), 600);
  limits.default_time_budget_s = 7200;  // above the cap
  o.set_time_budget_s(0);
  EXPECT_EQ(EffectiveTimeBudget(o, limits), 600);
}

TEST(Admission, CapsNameTheOptionAndTheFlag) {
  AdmissionLimits limits;
  limits.limit_iterations = 100;
  limits.limit_resolution = 512;
  limits.limit_time_budget_s = 60;
  const CaptureShape shape{7, 256};
  EXPECT_TRUE(Admit(PerPixel(256), shape, nullptr, limits).ok());

  pb::JobOptions o = PerPixel(1024);
  Status s = Admit(o, shape, nullptr, limits);
  EXPECT_EQ(s.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(s.message().find("options.working_resolution 1024"),
            std::string::npos);
  EXPECT_NE(s.message().find("--limit-resolution"), std::string::npos);
  EXPECT_EQ(DetailOf(s).reason, Reason::kOptionOverLimit);

  o = PerPixel(256);
  o.add_refine_resolutions(1024);
  EXPECT_NE(Admit(o, shape, nullptr, limits)
                .message()
                .find("options.refine_resolutions 1024"),
            std::string::npos);
  o = PerPixel(256);
  o.set_refine_iterations(101);
  EXPECT_NE(Admit(o, shape, nullptr, limits)
                .message()
                .find("options.refine_iterations 101"),
            std::string::npos);
  o = PerPixel(256);
  o.set_time_budget_s(61);
  EXPECT_NE(
      Admit(o, shape, nullptr, limits).message().find("--limit-time-budget"),
      std::string::npos);
}

TEST(Admission, MemoryLimitRefusesWhatCannotFit) {
  AdmissionLimits limits;
  limits.max_job_memory = int64_t{8} << 30;
  const CaptureShape shape{7, 1024};
  // The default output of a 7-photo 1024^2 capture: 256^2 with refinement
  // to 512^2 and 1024^2, within 8 GiB.
  pb::JobOptions fits = PerPixel(256);
  fits.add_refine_resolutions(512);
  fits.add_refine_resolutions(1024);
  EXPECT_TRUE(Admit(fits, shape, nullptr, limits).ok());
  pb::JobOptions huge = PerPixel(8192);
  Status s = Admit(huge, shape, nullptr, limits);
  EXPECT_EQ(s.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(s.message().find("--max-job-memory"), std::string::npos);
  EXPECT_EQ(DetailOf(s).reason, Reason::kJobMemory);
  EXPECT_NE(s.message().find("8.0 GiB"), std::string::npos) << s.message();
  // More views cost more; the photos alone cost something.
  EXPECT_GT(EstimateJobCost(fits, {7, 1024}, nullptr).peak_bytes,
            EstimateJobCost(fits, {3, 1024}, nullptr).peak_bytes);
  EXPECT_GT(EstimateJobCost(fits, {7, 2048}, nullptr).peak_bytes,
            EstimateJobCost(fits, {7, 1024}, nullptr).peak_bytes);
}

// On a GPU (max_job_device_memory set) the fit's tensors are priced
// against the GPU's memory and leave the host, which keeps the photos.
TEST(Admission, GpuJobsPriceTheFitOnTheDeviceAndTheRestOnTheHost) {
  const CaptureShape shape{7, 1024};
  pb::JobOptions job = PerPixel(1024);
  const CostEstimate cost = EstimateJobCost(job, shape, nullptr);
  ASSERT_GT(cost.fit_bytes, 0);
  ASSERT_LT(cost.fit_bytes, cost.peak_bytes);
  AdmissionLimits limits;
  // A host too small for the whole peak but big enough for the rest.
  limits.max_job_memory = (cost.peak_bytes - cost.fit_bytes) + (1 << 20);
  EXPECT_EQ(DetailOf(Admit(job, shape, nullptr, limits)).reason,
            Reason::kJobMemory);
  limits.max_job_device_memory = cost.fit_bytes;
  EXPECT_TRUE(Admit(job, shape, nullptr, limits).ok());

  limits.max_job_device_memory = cost.fit_bytes - 1;
  Status s = Admit(job, shape, nullptr, limits);
  EXPECT_EQ(s.code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(DetailOf(s).reason, Reason::kJobMemory);
  EXPECT_NE(s.message().find("GPU memory"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("--max-job-device-memory"), std::string::npos);

  // The host still holds the photos of a GPU job.
  limits.max_job_device_memory = cost.peak_bytes;
  limits.max_job_memory = (cost.peak_bytes - cost.fit_bytes) - 1;
  s = Admit(job, shape, nullptr, limits);
  EXPECT_NE(s.message().find("of host memory"), std::string::npos)
      << s.message();
  EXPECT_NE(s.message().find("--max-job-memory"), std::string::npos);
  // Without a GPU there is no device share to default to.
  EXPECT_EQ(DefaultJobDeviceMemoryBytes("cpu", 2), 0);
}

TEST(Admission, DefaultShareFollowsTheAddressSpaceLimit) {
  const int64_t unlimited = DefaultJobMemoryBytes(1);
  EXPECT_GT(unlimited, 0);
  EXPECT_LE(unlimited, static_cast<int64_t>(sysconf(_SC_PHYS_PAGES)) *
                           sysconf(_SC_PAGESIZE));
  EXPECT_EQ(DefaultJobMemoryBytes(2), unlimited / 2);
  // In a child: under an address-space cap, the share is of what is left.
  pid_t pid = fork();
  if (pid == 0) {
    std::ifstream statm("/proc/self/statm");
    int64_t pages = 0;
    statm >> pages;
    const int64_t used = pages * sysconf(_SC_PAGESIZE);
    const int64_t cap = used + (int64_t{2} << 30);
    rlimit limit{static_cast<rlim_t>(cap), static_cast<rlim_t>(cap)};
    if (setrlimit(RLIMIT_AS, &limit) != 0) _exit(2);
    const int64_t share = DefaultJobMemoryBytes(1);
    _exit(share > 0 && share <= (int64_t{2} << 30) * 7 / 10 + (1 << 20) ? 0
                                                                        : 1);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
}

// Runs tools/mgcost (one configuration per process) and returns its JSON.
nlohmann::json Measure(const std::vector<std::string>& args) {
  std::string cmd = std::string(MG_BINARY_DIR) + "/tools/mgcost";
  for (const std::string& a : args) cmd += " " + a;
  FILE* pipe = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (pipe && fgets(buf, sizeof(buf), pipe)) out += buf;
  if (!pipe || pclose(pipe) != 0) return nullptr;
  return nlohmann::json::parse(out, nullptr, false);
}

TEST(Admission, EstimateIsNeverBelowTheMeasuredPeak) {
  struct Config {
    std::string name;
    std::vector<std::string> args;
  };
  std::vector<Config> configs = {
      {"3 views 64 px, 32^2",
       {"--views 3 --photo 64 --working-resolution 32 --iterations 10",
        "--refine 0"}},
      {"7 views 128 px, 64^2 -> 128^2 (default refinement)",
       {"--views 7 --photo 128 --working-resolution 64 --iterations 10"}},
      {"7 views 256 px, 64^2 -> 256^2",
       {"--views 7 --photo 256 --working-resolution 64 --refine 256",
        "--iterations 5 --refine-iterations 5"}},
      {"3 views 512 px, 32^2 (photos dominate)",
       {"--views 3 --photo 512 --working-resolution 32 --iterations 5",
        "--refine 0"}},
  };
  const std::string models = mg::testing::MakeTempDir("mg-cost-");
  const std::string model = models + "/model";
  if (mg::testing::MakeTinyModel(model, 3)) {
    configs.push_back(
        {"materialgan 32^2 model, 3 views 64 px",
         {"--method materialgan --model " + model,
          "--views 3 --photo 64 --iterations 5 --trial-iterations 5"}});
  } else {
    ADD_FAILURE() << "no tiny model: " << model << ".log";
  }
  // With VGG-19 (the loss the public model ships with), whose activations
  // per view and pixel weigh most at the larger size.
  for (int resolution : {32, 64}) {
    const std::string vgg_model = models + "/vgg" + std::to_string(resolution);
    if (!mg::testing::MakeTinyModel(
            vgg_model, 4, "--vgg --resolution " + std::to_string(resolution))) {
      ADD_FAILURE() << "no tiny model: " << vgg_model << ".log";
      continue;
    }
    configs.push_back(
        {"materialgan+vgg " + std::to_string(resolution) + "^2, 7 views",
         {"--method materialgan --model " + vgg_model,
          "--views 7 --photo " + std::to_string(resolution) +
              " --iterations 5 --trial-iterations 5 --refine 0"}});
  }
  for (const Config& c : configs) {
    SCOPED_TRACE(c.name);
    nlohmann::json m = Measure(c.args);
    ASSERT_TRUE(m.is_object()) << "mgcost failed";
    const double estimated = m["estimated_peak_bytes"].get<double>();
    const double measured = m["measured_peak_bytes"].get<double>();
    std::printf("%-42s estimated %7.1f MB measured %7.1f MB\n", c.name.c_str(),
                estimated / 1e6, measured / 1e6);
    EXPECT_GT(measured, 0);
    EXPECT_GE(estimated, measured);
    // Not so loose that it refuses what fits: within 4x + 200 MB.
    EXPECT_LE(estimated, 4 * measured + 200e6);
  }
  fs::remove_all(models);
}

}  // namespace
}  // namespace mg::server
