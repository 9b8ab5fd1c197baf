#include "bench/mgbench/curve.h"

#include <torch/torch.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>

#include "bench/mgbench/metrics.h"
#include "core/engine/flash_renderer.h"
#include "core/engine/json_writer.h"
#include "core/engine/threads.h"

namespace mg::bench {

namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Counts the job's optimiser steps (one event per step, whatever the batch).
class StepCounter : public ProgressSink {
 public:
  void OnProgress(const ProgressEvent& e) override {
    if (e.kind == ProgressKind::kStep) ++steps;
  }
  int steps = 0;
};

std::vector<int64_t> Range(int64_t from, int64_t to) {
  std::vector<int64_t> v;
  for (int64_t i = from; i < to; ++i) v.push_back(i);
  return v;
}

std::string ErrorsJson(const ViewErrors& e) {
  JsonObject j;
  j.Add("input_rmse", e.input_rmse)
      .Add("heldout_rmse", e.heldout_rmse)
      .Add("heldout_ssim", e.heldout_ssim);
  return j.str();
}

}  // namespace

struct ViewEvaluator::AtResolution {
  std::unique_ptr<FlashRenderer> fit_renderer, held_renderer;
  torch::Tensor fit_photos, held_photos;  // [N,3,R,R]
};

ViewEvaluator::ViewEvaluator(const Scene& scene) {
  const int64_t n = scene.capture.num_views();
  fit_ = scene.capture.Select(Range(0, n - scene.holdout));
  held_ = scene.capture.Select(Range(n - scene.holdout, n));
}

const ViewEvaluator::AtResolution& ViewEvaluator::For(int64_t res) {
  auto& slot = cache_[res];
  if (!slot) {
    slot = std::make_shared<AtResolution>();
    slot->fit_renderer = std::make_unique<FlashRenderer>(fit_.lighting, res);
    slot->held_renderer = std::make_unique<FlashRenderer>(held_.lighting, res);
    slot->fit_photos = ResampleImages(fit_.images.to(torch::kFloat32), res);
    slot->held_photos = ResampleImages(held_.images.to(torch::kFloat32), res);
  }
  return *slot;
}

ViewErrors ViewEvaluator::Evaluate(const torch::Tensor& maps) {
  torch::NoGradGuard no_grad;
  auto m = maps.detach().to(torch::kFloat32).cpu();
  const auto& r = For(m.size(-1));
  ViewErrors e;
  e.input_rmse = Rmse(r.fit_renderer->Render(m)[0], r.fit_photos);
  auto held = r.held_renderer->Render(m)[0];
  e.heldout_rmse = Rmse(held, r.held_photos);
  e.heldout_ssim = Ssim(held, r.held_photos);
  return e;
}

RunRecord RunCurve(const Scene& scene, const BenchConfig& config,
                   const Model* model, int snapshot_every, int threads,
                   const PointSink& on_point) {
  SetEngineThreads(threads);
  RunRecord rec;
  rec.config = config.name;
  rec.scene = scene.name;
  rec.scene_kind = scene.kind;
  ReconstructOptions o = config.options;
  o.holdout = scene.holdout;
  if (!config.vgg) o.vgg_weight = 0;
  // Per-pixel fits work at the scene's size, like the generator's configs
  // (the engine's default, 256, would upsample small scenes).
  if (o.method == Method::kPerPixel)
    o.working_resolution = static_cast<int>(scene.capture.resolution());
  rec.options_json = o.ToJson();

  ViewEvaluator evaluator(scene);
  double eval_s = 0;
  const auto t0 = Clock::now();
  o.snapshot_every = snapshot_every;
  o.snapshot = [&](const torch::Tensor& maps, int iteration,
                   const std::string& stage) {
    const auto e0 = Clock::now();
    CurvePoint p;
    p.seconds = Since(t0) - eval_s;
    p.iteration = iteration;
    p.stage = stage;
    p.errors = evaluator.Evaluate(maps);
    rec.points.push_back(p);
    if (on_point) on_point(rec);
    eval_s += Since(e0);
  };
  StepCounter counter;
  const Model* m = o.method == Method::kPerPixel ? nullptr : model;
  auto result = Reconstruct(scene.capture, m, o, &counter, nullptr);
  rec.seconds = Since(t0) - eval_s;
  rec.eval_seconds = eval_s;
  rec.steps = counter.steps;
  if (!result.ok()) {
    rec.status = result.status().ToString();
    return rec;
  }
  rec.iterations = result->iterations;
  rec.trial_iterations = result->trial_iterations;
  rec.nonfinite_events = result->nonfinite_events;
  rec.start = result->start;
  rec.maps_finite = AllFinite(result->maps);
  rec.final_errors = evaluator.Evaluate(result->maps);
  rec.maps = result->maps;
  CurvePoint last;
  last.seconds = rec.seconds;
  last.iteration = rec.steps;
  last.stage = "final";
  last.errors = rec.final_errors;
  rec.points.push_back(last);
  if (scene.truth.defined()) rec.map_rmse = MapRmse(result->maps, scene.truth);
  return rec;
}

PointSink PeriodicWriter(const std::vector<RunRecord>& done, RunsWriter write,
                         double period_s) {
  auto last = std::make_shared<Clock::time_point>(Clock::now());
  return [&done, write, period_s, last](const RunRecord& partial) {
    if (Since(*last) < period_s) return;
    *last = Clock::now();
    std::vector<RunRecord> runs = done;
    runs.push_back(partial);
    runs.back().status = "running";
    if (Status s = write(runs); !s.ok())
      std::fprintf(stderr, "mgbench: %s\n", s.ToString().c_str());
  };
}

Status WriteFile(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  if (!f) return InternalError("cannot write " + path);
  return OkStatus();
}

std::string RunsToJson(const std::vector<RunRecord>& runs) {
  std::string out = "[\n";
  for (size_t i = 0; i < runs.size(); ++i) {
    const auto& r = runs[i];
    std::string points = "[";
    for (size_t k = 0; k < r.points.size(); ++k) {
      const auto& p = r.points[k];
      JsonObject j;
      j.Add("seconds", p.seconds)
          .Add("iteration", p.iteration)
          .Add("stage", p.stage)
          .Add("input_rmse", p.errors.input_rmse)
          .Add("heldout_rmse", p.errors.heldout_rmse)
          .Add("heldout_ssim", p.errors.heldout_ssim);
      points += (k ? "," : "") + j.str();
    }
    JsonObject maps;
    for (const auto& [k, v] : r.map_rmse) maps.Add(k, v);
    JsonObject j;
    j.Add("config", r.config)
        .Add("scene", r.scene)
        .Add("scene_kind", r.scene_kind)
        .Add("status", r.status)
        .Raw("points", points + "]")
        .Add("seconds", r.seconds)
        .Add("eval_seconds", r.eval_seconds)
        .Add("steps", r.steps)
        .Add("iterations", r.iterations)
        .Add("trial_iterations", r.trial_iterations)
        .Add("start", r.start)
        .Add("nonfinite_events", r.nonfinite_events)
        .Add("maps_finite", r.maps_finite)
        .Raw("final", ErrorsJson(r.final_errors))
        .Raw("map_rmse", r.map_rmse.empty() ? "null" : maps.str())
        .Raw("options", r.options_json);
    out += "  " + j.str() + (i + 1 < runs.size() ? ",\n" : "\n");
  }
  return out + "]\n";
}

}  // namespace mg::bench
