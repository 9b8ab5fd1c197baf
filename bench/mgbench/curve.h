// Error against wall-clock time of one configuration on one scene: the
// engine's snapshot hook hands over the current maps every k steps; their
// re-render error (fitted views) and held-out error are recorded with the
// run's clock, from which the evaluation's own time is subtracted.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "bench/mgbench/configs.h"
#include "bench/mgbench/scenes.h"
#include "core/engine/model.h"

namespace mg::bench {

struct ViewErrors {
  double input_rmse = 0;    // re-render of the fitted views
  double heldout_rmse = 0;  // held-out views
  double heldout_ssim = 0;
};

// Renders maps under a scene's fitted and held-out views and compares with
// the photos resampled to the maps' side (gamma-encoded values in [0,1]).
class ViewEvaluator {
 public:
  explicit ViewEvaluator(const Scene& scene);
  ViewErrors Evaluate(const torch::Tensor& maps);  // [1,9,R,R]

 private:
  struct AtResolution;
  const AtResolution& For(int64_t res);
  Capture fit_, held_;
  std::map<int64_t, std::shared_ptr<AtResolution>> cache_;
};

struct CurvePoint {
  double seconds = 0;  // since the run started, evaluation time excluded
  int iteration = 0;   // optimiser steps of the job so far
  std::string stage;
  ViewErrors errors;
};

struct RunRecord {
  std::string config, scene, scene_kind;
  std::string status = "ok";  // or the engine's error
  std::vector<CurvePoint> points;
  double seconds = 0;       // whole run, evaluation excluded
  double eval_seconds = 0;  // spent in snapshots (excluded above)
  int steps = 0;            // optimiser steps of the job
  int iterations = 0, trial_iterations = 0, nonfinite_events = 0;
  std::string start;
  bool maps_finite = true;
  ViewErrors final_errors;
  std::map<std::string, double> map_rmse;  // synthetic scenes only
  std::string options_json;
  torch::Tensor maps;  // the maps the job returned, on the CPU
};

// Called with the run so far after each of its points (in the time the
// run's seconds exclude).
using PointSink = std::function<void(const RunRecord& partial)>;

// Runs `config` (iterations already scaled) on `scene`. `model` may be null
// for per-pixel configs.
RunRecord RunCurve(const Scene& scene, const BenchConfig& config,
                   const Model* model, int snapshot_every, int threads,
                   const PointSink& on_point = nullptr);

// A PointSink that calls `write` with `done` and the partial run (status
// "running") at most every `period_s` seconds, so a run of hours leaves
// its curve as it goes.
using RunsWriter = std::function<Status(const std::vector<RunRecord>& runs)>;
PointSink PeriodicWriter(const std::vector<RunRecord>& done, RunsWriter write,
                         double period_s = 10);

// bench.json: a top-level array of runs with config, scene and points.
std::string RunsToJson(const std::vector<RunRecord>& runs);

// Writes `text` to `path`; the error names the path.
Status WriteFile(const std::string& path, const std::string& text);

}  // namespace mg::bench
