// The default (`adaptive`) against the public schedule on two quick-matrix
// scenes (docs/benchmarks.md, "Choosing the default"). Work is counted in
// optimiser steps (a batched step of two starts once): deterministic, and
// on a shared machine unlike seconds independent of the load; mgbench
// --quick reports the same in seconds. On both scenes the default must
// reach public's final held-out error within a third of public's steps
// (the bar): with torch's momentum decay 0.9 the in-manifold scene
// took 60 of 108 steps, with the default's 0.5 it takes 20.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct Reach {
  int public_steps = 0;
  int default_steps = -1;  // first step at or below public's final error
};

std::map<std::string, Reach> RunMatrix(const std::string& scenes) {
  std::map<std::string, Reach> out;
  const std::string binary = std::string(MG_BINARY_DIR) + "/bench/mgbench";
  EXPECT_TRUE(fs::exists(binary)) << binary << " not built";
  std::string tmpl =
      (fs::temp_directory_path() / "mg_test_adaptive_XXXXXX").string();
  if (!mkdtemp(tmpl.data())) {
    ADD_FAILURE() << "mkdtemp " << tmpl;
    return out;
  }
  const fs::path dir = tmpl;
  const std::string cmd = binary + " --quick --scenes " + scenes +
                          " --configs public,adaptive --threads 1 --out " +
                          dir.string() + " > " + (dir / "log.txt").string() +
                          " 2>&1";
  if (std::system(cmd.c_str()) != 0) {
    ADD_FAILURE() << std::ifstream(dir / "log.txt").rdbuf();
    return out;
  }
  std::ifstream f(dir / "bench.json");
  const json runs = json::parse(f);
  std::map<std::string, double> target;
  for (const auto& r : runs) {
    if (r.at("config") != "public") continue;
    target[r.at("scene")] = r.at("final").at("heldout_rmse");
    out[r.at("scene")].public_steps = r.at("steps");
  }
  for (const auto& r : runs) {
    if (r.at("config") != "adaptive") continue;
    const std::string scene = r.at("scene");
    for (const auto& p : r.at("points")) {
      if (p.at("heldout_rmse").get<double>() <= target.at(scene)) {
        out[scene].default_steps = p.at("iteration");
        break;
      }
    }
  }
  fs::remove_all(dir);
  return out;
}

TEST(AdaptiveDefault, ReachesPublicFinalErrorInAFractionOfItsSteps) {
  const auto reach = RunMatrix("manifold-1,glossy");
  ASSERT_EQ(reach.size(), 2u);
  for (const auto& [scene, r] : reach) {
    SCOPED_TRACE(scene);
    ASSERT_GT(r.public_steps, 0);
    ASSERT_GE(r.default_steps, 0) << "never reached public's final error";
    EXPECT_LE(3 * r.default_steps, r.public_steps)
        << r.default_steps << " of " << r.public_steps;
  }
}

}  // namespace
