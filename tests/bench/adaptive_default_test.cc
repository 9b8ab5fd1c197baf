// The default (`adaptive`) against the public schedule at full budgets on
// two quick-matrix scenes, one with the start race (cards-blue) and one
// without (docs/benchmarks.md, "Issue 23's targets"). Work is counted in
// optimiser steps, a race step of two starts twice: deterministic, and on
// a shared machine unlike seconds independent of the load; mgbench reports
// the same in seconds. The maps the default returns must score at or
// below public's final held-out error, at a fifth of public's work or less
// (measured: 148 and 100 of 1160; with the training-loss stop manifold-1
// took 281 and cards-blue ran to the 1000-step cap).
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

struct Outcome {
  double public_final = 0, returned = 0;
  int public_work = 0, default_work = 0;  // steps, race steps twice
};

int Work(const json& run) {
  return run.at("steps").get<int>() + run.at("trial_iterations").get<int>();
}

std::map<std::string, Outcome> RunMatrix(const std::string& scenes) {
  std::map<std::string, Outcome> out;
  const std::string binary = std::string(MG_BINARY_DIR) + "/bench/mgbench";
  EXPECT_TRUE(fs::exists(binary)) << binary << " not built";
  std::string tmpl =
      (fs::temp_directory_path() / "mg_test_adaptive_XXXXXX").string();
  if (!mkdtemp(tmpl.data())) {
    ADD_FAILURE() << "mkdtemp " << tmpl;
    return out;
  }
  const fs::path dir = tmpl;
  const std::string cmd = binary + " --quick --scale 1 --scenes " + scenes +
                          " --configs public,adaptive --threads 1 --out " +
                          dir.string() + " > " + (dir / "log.txt").string() +
                          " 2>&1";
  if (std::system(cmd.c_str()) != 0) {
    ADD_FAILURE() << std::ifstream(dir / "log.txt").rdbuf();
    return out;
  }
  std::ifstream f(dir / "bench.json");
  const json runs = json::parse(f);
  for (const auto& r : runs) {
    Outcome& o = out[r.at("scene")];
    const double last = r.at("points").back().at("heldout_rmse");
    if (r.at("config") == "public") {
      o.public_final = last;
      o.public_work = Work(r);
    } else if (r.at("config") == "adaptive") {
      o.returned = last;
      o.default_work = Work(r);
    }
  }
  fs::remove_all(dir);
  return out;
}

TEST(AdaptiveDefault, BeatsPublicsFinalErrorInAFifthOfItsWork) {
  const auto outcomes = RunMatrix("manifold-1,cards-blue");
  ASSERT_EQ(outcomes.size(), 2u);
  for (const auto& [scene, o] : outcomes) {
    SCOPED_TRACE(scene);
    ASSERT_GT(o.public_work, 1000);
    ASSERT_GT(o.default_work, 0);
    EXPECT_LE(o.returned, o.public_final);
    EXPECT_LE(5 * o.default_work, o.public_work)
        << o.default_work << " of " << o.public_work;
  }
}

}  // namespace
