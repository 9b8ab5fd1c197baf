#include "bench/mgbench/configs.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace mg::bench {

namespace {

// The public code: a fresh Adam every step, lr 0.02, 1000 iterations,
// 80-iteration trials of both starts, the winner rerun from scratch.
// (core/engine/optim/defaults.h kPublicDefaults).
ReconstructOptions PublicOptions() {
  ReconstructOptions o;
  o.init = InitMode::kPublic;
  o.optimizer = kPublicDefaults.optimizer;
  o.lr = kPublicDefaults.lr;
  o.adam_beta1 = kPublicDefaults.adam_beta1;
  o.iterations = kPublicDefaults.iterations;
  o.trial_iterations = kPublicDefaults.trial_iterations;
  o.refine_iterations = kPublicDefaults.refine_iterations;
  o.refine_lr = kPublicDefaults.refine_lr;
  o.public_mode = true;
  return o;
}

// The paper: 2000 iterations at lr 0.01, both starts run to the end.
ReconstructOptions PaperOptions() {
  ReconstructOptions o = PublicOptions();
  o.init = InitMode::kPaper;
  o.optimizer = kPaperDefaults.optimizer;
  o.lr = kPaperDefaults.lr;
  o.adam_beta1 = kPaperDefaults.adam_beta1;
  o.iterations = kPaperDefaults.iterations;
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
  o.validation_min_iterations = Scaled(o.validation_min_iterations, scale);
  o.validation_least_patience = Scaled(o.validation_least_patience, scale);
  o.validation_expected_iterations =
      Scaled(o.validation_expected_iterations, scale);
  if (o.warmup_steps > 0) o.warmup_steps = Scaled(o.warmup_steps, scale);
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

namespace {

Status ApplyModifier(const std::string& modifier, ReconstructOptions& o) {
  const size_t eq = modifier.find('=');
  const std::string key = modifier.substr(0, eq);
  const std::string value =
      eq == std::string::npos ? "" : modifier.substr(eq + 1);
  auto bad = [&] {
    return InvalidArgumentError(
        "config modifier '" + modifier +
        "': expected optimizer=adam|public, "
        "schedule=alternate|joint|sequential, decay=constant|cosine, "
        "phase-steps=N, lr=X, beta1=X (below 1), lr-final=X, warmup=N, "
        "noise-lr=X, trials=N, "
        "min=N, max=N, window=N, tol=X, val=N, val-min=N, val-tol=X, "
        "patience=X, val-window=N, halvings=N, halving-window=N, last=0|1, "
        "vgg-views=N or polish=0|1");
  };
  if (key == "schedule") {
    if (value == "alternate") {
      o.schedule = PhaseSchedule::kAlternate;
    } else if (value == "joint") {
      o.schedule = PhaseSchedule::kJoint;
    } else if (value == "sequential") {
      o.schedule = PhaseSchedule::kSequential;
    } else {
      return bad();
    }
    return OkStatus();
  }
  if (key == "decay") {
    if (value != "constant" && value != "cosine") return bad();
    o.lr_decay = value == "cosine" ? LrDecay::kCosine : LrDecay::kConstant;
    return OkStatus();
  }
  if (key == "optimizer") {
    if (value != "adam" && value != "public") return bad();
    o.optimizer = value == "adam" ? OptimizerMode::kAdam
                                  : OptimizerMode::kPublicFreshAdam;
    return OkStatus();
  }
  char* end = nullptr;
  const double x = std::strtod(value.c_str(), &end);
  if (value.empty() || *end != '\0' || !(x >= 0)) return bad();
  const int n = static_cast<int>(std::lround(x));
  if (key == "lr") {
    o.lr = x;
  } else if (key == "beta1") {
    if (x >= 1) return bad();
    o.adam_beta1 = x;
  } else if (key == "lr-final") {
    o.lr_final = x;
  } else if (key == "warmup") {
    o.warmup_steps = n;
  } else if (key == "noise-lr") {
    o.noise_lr_scale = x;
  } else if (key == "trials") {
    o.trial_iterations = n;
  } else if (key == "min") {
    o.min_iterations = n;
  } else if (key == "max") {
    o.max_iterations = n;
  } else if (key == "window") {
    o.window = n;
  } else if (key == "tol") {
    o.rel_tolerance = x;
  } else if (key == "val") {
    o.validation_views = n;
  } else if (key == "val-min") {
    o.validation_min_iterations = n;
  } else if (key == "val-tol") {
    o.validation_tolerance = x;
  } else if (key == "patience") {
    o.validation_patience = x;
  } else if (key == "val-window") {
    o.validation_least_patience = n;
  } else if (key == "halvings") {
    o.validation_halvings = n;
  } else if (key == "halving-window") {
    o.validation_halving_patience = n;
  } else if (key == "last") {
    if (n > 1) return bad();
    o.validation_last_after_halvings = n == 1;
  } else if (key == "phase-steps") {
    o.phase_steps = n;
  } else if (key == "vgg-views") {
    o.vgg_views = n;
  } else if (key == "polish") {
    if (n > 1) return bad();
    o.refine_at_working = n == 1;
  } else {
    return bad();
  }
  return OkStatus();
}

}  // namespace

StatusOr<std::vector<BenchConfig>> SelectConfigs(const std::string& names) {
  auto all = StandardConfigs();
  if (names.empty()) return all;
  std::vector<BenchConfig> out;
  std::stringstream ss(names);
  std::string name;
  while (std::getline(ss, name, ',')) {
    // "base+key=value+...": a standard config with options changed, for
    // measuring one lever against its base in the same run.
    std::stringstream parts(name);
    std::string base;
    std::getline(parts, base, '+');
    auto it = std::find_if(all.begin(), all.end(), [&](const BenchConfig& b) {
      return b.name == base;
    });
    if (it == all.end()) {
      std::string known;
      for (const auto& b : all) known += (known.empty() ? "" : ", ") + b.name;
      return InvalidArgumentError("unknown config '" + base +
                                  "' (known: " + known + ")");
    }
    BenchConfig config = *it;
    config.name = name;
    std::string modifier;
    while (std::getline(parts, modifier, '+')) {
      MG_RETURN_IF_ERROR(ApplyModifier(modifier, config.options));
      config.description += "; " + modifier;
    }
    out.push_back(config);
  }
  return out;
}

}  // namespace mg::bench
