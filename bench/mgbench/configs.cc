#include "bench/mgbench/configs.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace mg::bench {

namespace {

// The public code: a fresh Adam every step, lr 0.02, 1000 iterations,
// 80-iteration trials of both starts, the winner rerun from scratch.
ReconstructOptions PublicOptions() {
  ReconstructOptions o;
  o.init = InitMode::kPublic;
  o.optimizer = OptimizerMode::kPublicFreshAdam;
  o.lr = 0.02;
  o.iterations = 1000;
  o.public_mode = true;
  return o;
}

// The paper: 2000 iterations at lr 0.01, both starts run to the end.
ReconstructOptions PaperOptions() {
  ReconstructOptions o = PublicOptions();
  o.init = InitMode::kPaper;
  o.lr = 0.01;
  o.iterations = 2000;
  return o;
}

int Scaled(int n, double scale) {
  return std::max(1, static_cast<int>(std::lround(n * scale)));
}

}  // namespace

void ScaleIterations(ReconstructOptions& o, double scale) {
  if (o.iterations > 0) o.iterations = Scaled(o.iterations, scale);
  o.min_iterations = Scaled(o.min_iterations, scale);
  o.max_iterations = Scaled(o.max_iterations, scale);
  o.window = Scaled(o.window, scale);
  o.trial_iterations = Scaled(o.trial_iterations, scale);
  o.refine_iterations = Scaled(o.refine_iterations, scale);
}

std::vector<BenchConfig> StandardConfigs() {
  std::vector<BenchConfig> c;
  c.push_back({"public", "fresh Adam, lr 0.02, 1000 its, public init, VGG",
               PublicOptions(), true});
  {
    BenchConfig b{"public-persistent", "public with persistent Adam",
                  PublicOptions(), true};
    b.options.optimizer = OptimizerMode::kAdam;
    c.push_back(b);
  }
  c.push_back({"public-novgg", "public, MSE only", PublicOptions(), false});
  c.push_back({"paper", "fresh Adam, lr 0.01, 2000 its, both starts",
               PaperOptions(), true});
  {
    BenchConfig b{"paper-persistent", "paper with persistent Adam",
                  PaperOptions(), true};
    b.options.optimizer = OptimizerMode::kAdam;
    c.push_back(b);
  }
  c.push_back({"adaptive", "project default (ReconstructOptions{})",
               ReconstructOptions(), true});
  c.push_back({"adaptive-novgg", "project default, MSE only",
               ReconstructOptions(), false});
  {
    BenchConfig b{"perpixel", "per-pixel baseline, project default",
                  ReconstructOptions(), false};
    b.options.method = Method::kPerPixel;
    c.push_back(b);
  }
  return c;
}

StatusOr<std::vector<BenchConfig>> SelectConfigs(const std::string& names) {
  auto all = StandardConfigs();
  if (names.empty()) return all;
  std::vector<BenchConfig> out;
  std::stringstream ss(names);
  std::string name;
  while (std::getline(ss, name, ',')) {
    auto it = std::find_if(all.begin(), all.end(), [&](const BenchConfig& b) {
      return b.name == name;
    });
    if (it == all.end()) {
      std::string known;
      for (const auto& b : all) known += (known.empty() ? "" : ", ") + b.name;
      return InvalidArgumentError("unknown config '" + name +
                                  "' (known: " + known + ")");
    }
    out.push_back(*it);
  }
  return out;
}

}  // namespace mg::bench
