// Runs the mgbench binary on a minimal matrix (16^2, iteration counts x0.02)
// and checks bench.json: the schema the acceptance check reads, clocks that
// only move forward, and finite errors in the range of [0,1] pixel values;
// and scripts/bench-targets, which reads issue 23's targets off bench.json.
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kBinary = std::string(MG_BINARY_DIR) + "/bench/mgbench";

// A new folder per call: concurrent or repeated runs never share one.
fs::path FreshDir(const std::string& name) {
  std::string tmpl =
      (fs::temp_directory_path() / ("mg_test_bench_" + name + "_XXXXXX"))
          .string();
  if (!mkdtemp(tmpl.data())) ADD_FAILURE() << "mkdtemp " << tmpl;
  return tmpl;
}

int RunBench(const std::string& args, const fs::path& out) {
  const std::string cmd = kBinary + " " + args + " --threads 1 --out " +
                          out.string() + " > " + (out / "log.txt").string() +
                          " 2>&1";
  return std::system(cmd.c_str());
}

json ReadJson(const fs::path& path) {
  std::ifstream f(path);
  return json::parse(f);
}

TEST(Mgbench, MinimalMatrixWritesAValidBenchJson) {
  ASSERT_TRUE(fs::exists(kBinary)) << kBinary << " not built";
  const auto out = FreshDir("matrix");
  ASSERT_EQ(RunBench("--quick --scale 0.02 --res 16 --snapshot-every 1 "
                     "--scenes manifold-1,diffuse "
                     "--configs public,adaptive,perpixel",
                     out),
            0)
      << std::ifstream(out / "log.txt").rdbuf();
  const json runs = ReadJson(out / "bench.json");
  ASSERT_TRUE(runs.is_array());
  ASSERT_EQ(runs.size(), 6u);  // 3 configs x 2 scenes
  std::set<std::string> configs, scenes;
  for (const auto& run : runs) {
    SCOPED_TRACE(run.dump().substr(0, 200));
    ASSERT_TRUE(run.at("config").is_string());
    ASSERT_TRUE(run.at("scene").is_string());
    EXPECT_EQ(run.at("status"), "ok");
    configs.insert(run["config"].get<std::string>());
    scenes.insert(run["scene"].get<std::string>());
    const auto& points = run.at("points");
    ASSERT_TRUE(points.is_array());
    // public at x0.02: trial 2 steps of both starts + 20 main steps, one
    // point per step plus the final one.
    ASSERT_GE(points.size(), 3u);
    double last_s = -1;
    int last_it = -1;
    for (const auto& p : points) {
      const double s = p.at("seconds"), e = p.at("input_rmse"),
                   h = p.at("heldout_rmse");
      const int it = p.at("iteration");
      EXPECT_GT(s, last_s);  // wall clock since the run started
      EXPECT_GE(it, last_it);
      EXPECT_TRUE(std::isfinite(e) && e >= 0 && e <= 1) << e;
      EXPECT_TRUE(std::isfinite(h) && h >= 0 && h <= 1) << h;
      last_s = s;
      last_it = it;
    }
    // The last point is the returned maps, at the total step count.
    EXPECT_EQ(points.back().at("iteration"), run.at("steps"));
    EXPECT_TRUE(run.at("maps_finite").get<bool>());
    EXPECT_TRUE(run.at("map_rmse").is_object());  // both scenes synthetic
  }
  EXPECT_EQ(configs, (std::set<std::string>{"public", "adaptive", "perpixel"}));
  EXPECT_EQ(scenes, (std::set<std::string>{"manifold-1", "diffuse"}));
  // Plots: one per scene and one per config.
  EXPECT_TRUE(fs::exists(out / "plots" / "scene-diffuse.png"));
  EXPECT_TRUE(fs::exists(out / "plots" / "config-public.png"));
  if (!HasFailure()) fs::remove_all(out);  // kept for a look when it failed
}

TEST(Mgbench, StabilityStressEndsWithFiniteMapsOnly) {
  ASSERT_TRUE(fs::exists(kBinary)) << kBinary << " not built";
  const auto out = FreshDir("stability");
  ASSERT_EQ(RunBench("--stability --res 16 --scale 0.01", out), 0)
      << std::ifstream(out / "log.txt").rdbuf();
  const json s = ReadJson(out / "stability.json");
  const auto& summary = s.at("summary");
  EXPECT_EQ(summary.at("runs_ending_with_nonfinite_maps"), 0);
  EXPECT_EQ(summary.at("runs").get<int>(), s.at("runs").size());
  int events = 0;
  for (const auto& r : s.at("runs"))
    if (r.at("status") == "ok") events += r.at("nonfinite_events").get<int>();
  EXPECT_EQ(summary.at("nonfinite_events").get<int>(), events);
  EXPECT_TRUE(std::isfinite(
      s.at("precision").at("relative_loss_difference").get<double>()));
  if (!HasFailure()) fs::remove_all(out);
}

// The TF32 measurement scripts/gpu-bench makes on a GPU, run on the CPU:
// there TF32 does not exist, so the generator and VGG match the CPU
// reference exactly under both settings, and the float32 renderer differs
// from the float64 one by float32 rounding only.
TEST(Mgbench, Tf32MeasurementComparesBothSettingsToTheCpuReference) {
  ASSERT_TRUE(fs::exists(kBinary)) << kBinary << " not built";
  const auto out = FreshDir("tf32");
  ASSERT_EQ(RunBench("--tf32-error --gen-res 16 --gen-channels 16", out), 0)
      << std::ifstream(out / "log.txt").rdbuf();
  const json t = ReadJson(out / "tf32_error.json");
  EXPECT_EQ(t.at("device"), "cpu");
  EXPECT_EQ(t.at("resolution"), 16);
  const auto& settings = t.at("settings");
  ASSERT_EQ(settings.size(), 2u);
  EXPECT_EQ(settings[0].at("tf32"), false);
  EXPECT_EQ(settings[1].at("tf32"), true);
  for (const auto& s : settings) {
    SCOPED_TRACE(s.dump().substr(0, 300));
    EXPECT_EQ(s.at("generator_maps").at("max_abs").get<double>(), 0);
    ASSERT_EQ(s.at("vgg").size(), 4u);
    for (const auto& layer : s.at("vgg"))
      EXPECT_EQ(layer.at("max_abs_relative").get<double>(), 0);
    const double renderer = s.at("renderer_float32").at("max_abs");
    EXPECT_GT(renderer, 0);  // float32 against float64
    EXPECT_LT(renderer, 1e-3);
    EXPECT_GT(s.at("forward_pass_seconds").get<double>(), 0);
  }
  EXPECT_EQ(t.at("tf32_within_tolerance"), true);
  if (!HasFailure()) fs::remove_all(out);
}

// A run of `config` on `scene`: points (iteration, seconds, held-out).
json BenchRun(const std::string& config, const std::string& scene,
              const std::vector<std::array<double, 3>>& points) {
  json run = {{"config", config}, {"scene", scene}, {"status", "ok"}};
  for (const auto& [it, s, e] : points)
    run["points"].push_back(
        {{"iteration", int(it)}, {"seconds", s}, {"heldout_rmse", e}});
  return run;
}

// scripts/bench-targets reads issue 23's three targets off the curves:
// quality (returned <= public's final), a stop within 1.3x of the first
// point within 1 % of the result, and a wall time within 1/5 of public's.
TEST(BenchTargets, NamesEachMissedTargetAndFailsOnAny) {
  const auto out = FreshDir("targets");
  const json runs = {
      BenchRun("public", "met", {{0, 0, 0.3}, {1080, 100, 0.10}}),
      // Reaches 0.0900 at 10 s, within 1 % of it from then: stops at 12 s.
      BenchRun("adaptive", "met",
               {{0, 0, 0.3}, {50, 10, 0.0905}, {60, 12, 0.0900}}),
      BenchRun("public", "slow", {{0, 0, 0.3}, {1080, 100, 0.10}}),
      // Good enough at 10 s but runs on to 50 s: 5x, and half public's time.
      BenchRun("adaptive", "slow",
               {{0, 0, 0.3}, {50, 10, 0.0900}, {250, 50, 0.0899}}),
      BenchRun("public", "worse", {{0, 0, 0.3}, {1080, 100, 0.10}}),
      BenchRun("adaptive", "worse", {{0, 0, 0.3}, {50, 10, 0.12}})};
  std::ofstream(out / "bench.json") << runs.dump();
  const std::string cmd = std::string(MG_SOURCE_DIR) +
                          "/scripts/bench-targets " +
                          (out / "bench.json").string() + " > " +
                          (out / "table.txt").string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  std::ifstream in(out / "table.txt");
  std::map<std::string, std::string> rows;
  for (std::string line; std::getline(in, line);)
    rows[line.substr(0, line.find(' '))] = line;
  EXPECT_EQ(rows["met"].find("\u2717"), std::string::npos) << rows["met"];
  EXPECT_NE(rows["met"].find("1.20x"), std::string::npos) << rows["met"];
  EXPECT_NE(rows["slow"].find("5.00x \u2717"), std::string::npos)
      << rows["slow"];
  EXPECT_NE(rows["slow"].find("0.500 \u2717"), std::string::npos)
      << rows["slow"];
  EXPECT_NE(rows["worse"].find("0.1200 \u2717"), std::string::npos)
      << rows["worse"];
  EXPECT_NE(rows["3"].find("3 scenes, 3 target(s) missed"), std::string::npos)
      << rows["3"];
  if (!HasFailure()) fs::remove_all(out);
}

// --default reads a screened variant of the same run as the default; scenes
// without it are left out.
TEST(BenchTargets, ReadsANamedVariantAsTheDefault) {
  const auto out = FreshDir("targets-variant");
  const json runs = {
      BenchRun("public", "slow", {{0, 0, 0.3}, {1080, 100, 0.10}}),
      BenchRun("adaptive", "slow",
               {{0, 0, 0.3}, {50, 10, 0.0900}, {250, 50, 0.0899}}),
      BenchRun("adaptive+tol=0.01", "slow",
               {{0, 0, 0.3}, {50, 10, 0.0905}, {60, 12, 0.0900}}),
      BenchRun("public", "other", {{0, 0, 0.3}, {1080, 100, 0.10}}),
      BenchRun("adaptive", "other", {{0, 0, 0.3}, {50, 10, 0.12}})};
  std::ofstream(out / "bench.json") << runs.dump();
  const std::string cmd =
      std::string(MG_SOURCE_DIR) + "/scripts/bench-targets " +
      (out / "bench.json").string() + " --default adaptive+tol=0.01 > " +
      (out / "table.txt").string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  std::ifstream in(out / "table.txt");
  const std::string text((std::istreambuf_iterator<char>(in)),
                         std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("slow"), std::string::npos) << text;
  EXPECT_EQ(text.find("other"), std::string::npos) << text;
  EXPECT_NE(text.find("1 scenes, 0 target(s) missed"), std::string::npos)
      << text;
  if (!HasFailure()) fs::remove_all(out);
}

TEST(Mgbench, RejectsUnknownConfigsByName) {
  ASSERT_TRUE(fs::exists(kBinary)) << kBinary << " not built";
  const auto out = FreshDir("bad");
  EXPECT_NE(RunBench("--quick --configs nosuch", out), 0);
  std::ifstream log(out / "log.txt");
  std::string text((std::istreambuf_iterator<char>(log)),
                   std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("unknown config 'nosuch'"), std::string::npos) << text;
  if (!HasFailure()) fs::remove_all(out);
}

}  // namespace

// scripts/gpu-bench's mode on the CPU with a tiny generator: the default,
// public and paper jobs through Reconstruct, the default one timed whole
// with its preview, each configuration's curve and its time to public's
// final held-out error.
TEST(Mgbench, DeviceJobsRecordsTheDefaultJobAndEachSchedule) {
  const auto out = FreshDir("device_jobs");
  ASSERT_EQ(RunBench("--device-jobs --device cpu --res 64 --gen-res 32 "
                     "--gen-channels 16 --scale 0.02 --snapshot-every 2",
                     out),
            0)
      << std::ifstream(out / "log.txt").rdbuf();
  const json j = ReadJson(out / "device_jobs.json");
  EXPECT_EQ(j.at("device"), "cpu");
  EXPECT_EQ(j.at("photo_resolution"), 64);
  const json& job = j.at("default_job");
  EXPECT_EQ(job.at("config"), "adaptive");
  EXPECT_GT(job.at("reconstruct_seconds").get<double>(), 0);
  EXPECT_GT(job.at("preview_seconds").get<double>(), 0);
  const double heldout = job.at("heldout_rmse").get<double>();
  EXPECT_TRUE(heldout > 0 && heldout < 1) << heldout;
  std::set<std::string> names;
  for (const auto& c : j.at("configs")) {
    SCOPED_TRACE(c.dump());
    names.insert(c.at("config").get<std::string>());
    EXPECT_EQ(c.at("status"), "ok");
    EXPECT_GT(c.at("steps").get<int>(), 0);
    EXPECT_GT(c.at("step_ms").get<double>(), 0);
  }
  EXPECT_EQ(names, (std::set<std::string>{"adaptive", "public", "paper"}));
  EXPECT_GT(j.at("public_final_heldout_rmse").get<double>(), 0);
  EXPECT_EQ(j.at("curves").size(), 3u);
}

// The same jobs on the bundled capture at its own size (512^2): the
// default refines to it, and each job's held-out error is scored there.
TEST(Mgbench, DeviceJobsRunTheBundledCaptureAtItsOwnSize) {
  const auto out = FreshDir("device_jobs_cards");
  ASSERT_EQ(RunBench("--device-jobs --device cpu --scenes cards-blue "
                     "--gen-res 32 --gen-channels 16 --scale 0.02 "
                     "--configs adaptive,public --snapshot-every 2",
                     out),
            0)
      << std::ifstream(out / "log.txt").rdbuf();
  const json j = ReadJson(out / "device_jobs.json");
  EXPECT_EQ(j.at("scene"), "cards-blue");
  EXPECT_EQ(j.at("photo_resolution"), 512);
  EXPECT_EQ(j.at("views"), 7);
  ASSERT_EQ(j.at("curves").size(), 2u);
  for (const auto& run : j.at("curves")) {
    SCOPED_TRACE(run.at("config").dump());
    // The returned maps are at the photos' size: the last stage refined.
    EXPECT_EQ(run.at("points").back().at("stage"), "final");
    bool refined = false;
    for (const auto& p : run.at("points"))
      refined = refined || p.at("stage") == "refine";
    EXPECT_TRUE(refined);
  }
  EXPECT_NE(RunBench("--device-jobs --scenes nosuch", FreshDir("dj_bad")), 0);
}
