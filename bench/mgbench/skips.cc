#include "bench/mgbench/skips.h"

#include <torch/torch.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <utility>

#include "bench/mgbench/configs.h"
#include "bench/mgbench/curve.h"
#include "bench/mgbench/scenes.h"
#include "core/engine/flash_renderer.h"
#include "core/engine/json_writer.h"
#include "core/engine/optim/fit_loop.h"
#include "core/engine/optim/image_loss.h"
#include "core/engine/optim/latent_problem.h"
#include "core/engine/optim/starts.h"
#include "core/engine/threads.h"
#ifdef MG_BENCH_IO
#include "bench/mgbench/registration_cost.h"
#endif

namespace mg::bench {

namespace {

using Clock = std::chrono::steady_clock;

// One variant of a skip: RunRecord::config is its label.
std::string ToJson(const RunRecord& r) {
  const ViewErrors& e = r.final_errors;
  JsonObject j;
  j.Add("variant", r.config)
      .Add("status", r.status)
      .Add("seconds", r.seconds)
      .Add("steps", r.steps)
      .Add("start", r.start)
      .Add("input_rmse", e.input_rmse)
      .Add("heldout_rmse", e.heldout_rmse)
      .Add("heldout_ssim", e.heldout_ssim);
  std::printf("    %-28s %7.2f s %5d steps  heldout %.4f  input %.4f %s\n",
              r.config.c_str(), r.seconds, r.steps, e.heldout_rmse,
              e.input_rmse, r.start.c_str());
  std::fflush(stdout);
  return j.str();
}

RunRecord Run(const std::string& label, const Scene& scene,
              ReconstructOptions o, const Model& model, bool vgg, int threads) {
  return RunCurve(scene, {label, "", std::move(o), vgg}, &model, 0, threads);
}

std::string Group(const std::string& name, const std::string& scene,
                  const std::vector<RunRecord>& ms, const std::string& note) {
  std::string list = "[";
  for (size_t i = 0; i < ms.size(); ++i) list += (i ? "," : "") + ToJson(ms[i]);
  JsonObject j;
  j.Add("skip", name)
      .Add("scene", scene)
      .Add("note", note)
      .Raw("variants", list + "]");
  return j.str();
}

ReconstructOptions Scaled(ReconstructOptions o, double scale) {
  ScaleIterations(o, scale);
  return o;
}

// Latent fit from the mean start with noise optimised only at layers whose
// resolution exceeds `min_noise_res` (0 = all, a huge value = none).
RunRecord CoarseNoiseRun(const std::string& label, const Scene& scene,
                         const Model& model, int iterations,
                         int min_noise_res) {
  const auto t0 = Clock::now();
  const int64_t n = scene.capture.num_views();
  std::vector<int64_t> fit_idx;
  for (int64_t i = 0; i < n - scene.holdout; ++i) fit_idx.push_back(i);
  const Capture fit = scene.capture.Select(fit_idx);
  const int res = model.generator->architecture().resolution;
  FlashRenderer renderer(fit.lighting, res);
  ImageLossOptions lo;
  lo.black_leak = 0.01;
  ImageLoss loss(ResampleImages(fit.images, res), nullptr, lo);
  LatentProblem lp(*model.generator, renderer, loss, {MeanStart(model)},
                   renderer.light_power(), false);
  auto& noise = lp.problem().groups[1].tensors;
  const auto& layers = model.generator->architecture().noise_resolutions;
  std::vector<torch::Tensor> kept;
  for (size_t i = 0; i < noise.size(); ++i)
    if (layers[i] > min_noise_res) kept.push_back(noise[i]);
  RunRecord m;
  m.config = label;
  m.start = std::to_string(kept.size()) + "/" + std::to_string(noise.size()) +
            " noise layers";
  noise = kept;
  if (noise.empty()) lp.problem().groups.erase(lp.problem().groups.begin() + 1);
  FitSettings fs;
  fs.stage = "optimise";
  fs.start = "mean";
  fs.iterations = iterations;
  FitContext ctx;
  ctx.job_start = t0;
  auto out = RunFit(lp.problem(), fs, ctx);
  m.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  m.steps = ctx.done_steps;
  if (!out.ok()) {
    m.status = out.status().ToString();
    return m;
  }
  torch::NoGradGuard ng;
  ViewEvaluator eval(scene);
  m.final_errors = eval.Evaluate(lp.Maps());
  return m;
}

}  // namespace

Status RunSkips(const SkipSettings& s, const std::string& out_dir) {
  std::filesystem::create_directories(out_dir);
  SetEngineThreads(s.threads);
  RandomModelSpec spec = s.generator;
  spec.resolution = s.resolution;
  std::string note;
  MG_ASSIGN_OR_RETURN(Model model, LoadOrRandomModel(s.model_dir, spec, &note));
  auto vgg = model.vgg;
  if (!vgg) {
    MG_ASSIGN_OR_RETURN(vgg, RandomVgg(spec.seed + 1000));
  }
  model.vgg = nullptr;  // MSE only unless a measurement asks for VGG
  const int res = model.generator->architecture().resolution;
  const std::string cache = out_dir + "/cache";
  // The specular start is derived once per model and cached, as in a
  // deployment; derive it before any timing.
  MG_RETURN_IF_ERROR(SpecularStart(model, cache).status());

  std::vector<Scene> scenes;
  scenes.push_back(InManifoldScene(model, 1, 7));
  for (const char* kind : {"diffuse", "glossy"}) {
    MG_ASSIGN_OR_RETURN(Scene sc, ProceduralScene(kind, res, 7, 7));
    scenes.push_back(std::move(sc));
  }
  ReconstructOptions base;
  base.cache_dir = cache;
  std::vector<std::string> groups;

  std::printf("early stopping (adaptive stop vs the fixed maximum):\n");
  for (const auto& sc : scenes) {
    std::printf("  %s\n", sc.name.c_str());
    ReconstructOptions adaptive = Scaled(base, s.scale);
    ReconstructOptions fixed = adaptive;
    fixed.iterations = fixed.max_iterations;
    groups.push_back(
        Group("early_stopping", sc.name,
              {Run("adaptive stop", sc, adaptive, model, false, s.threads),
               Run("fixed max", sc, fixed, model, false, s.threads)},
              "adaptive: rel_tolerance over a window, min/max iterations"));
  }

  std::printf("specular start (ShowsHighlights decides in adaptive):\n");
  for (const auto& sc : scenes) {
    const bool hl = ShowsHighlights(ResampleImages(sc.capture.images, res));
    std::printf("  %s (highlights: %s)\n", sc.name.c_str(), hl ? "yes" : "no");
    std::vector<RunRecord> ms;
    for (auto [label, init] : std::vector<std::pair<std::string, InitMode>>{
             {"mean only", InitMode::kMean},
             {"race both (adaptive)", InitMode::kAdaptive},
             {"paper: both to the end", InitMode::kPaper}}) {
      ReconstructOptions o = Scaled(base, s.scale);
      o.init = init;
      if (init == InitMode::kAdaptive && !hl) {
        // Force the race to measure what the skip saves.
        o.init = InitMode::kPaper;
        o.iterations = o.trial_iterations;
        label = "race both (forced)";
      }
      if (init == InitMode::kPaper) o.iterations = o.max_iterations;
      ms.push_back(Run(label, sc, o, model, false, s.threads));
    }
    groups.push_back(
        Group("specular_start", sc.name, ms,
              std::string("highlights detected: ") + (hl ? "yes" : "no")));
  }

  std::printf("VGG per phase (random VGG-19: timing real, errors not):\n");
  {
    Model with_vgg = model;
    with_vgg.vgg = vgg;
    const Scene& sc = scenes[0];
    std::vector<RunRecord> ms;
    ReconstructOptions o = Scaled(base, s.scale);
    o.init = InitMode::kMean;
    o.iterations = o.max_iterations;
    const std::vector<double> zero(4, 0.0);
    ms.push_back(Run("MSE only", sc, o, with_vgg, false, s.threads));
    ms.push_back(Run("VGG both phases", sc, o, with_vgg, true, s.threads));
    ReconstructOptions w_only = o;
    w_only.vgg_layer_weights_n = zero;
    ms.push_back(
        Run("VGG in W+ phase only", sc, w_only, with_vgg, true, s.threads));
    ReconstructOptions n_only = o;
    n_only.vgg_layer_weights_w = zero;
    ms.push_back(
        Run("VGG in noise phase only", sc, n_only, with_vgg, true, s.threads));
    groups.push_back(Group(
        "vgg_per_phase", sc.name, ms,
        "zero layer weights still evaluate VGG: the engine computes the "
        "features whenever vgg_weight > 0, so a per-phase skip saves time "
        "only if the engine learns to skip all-zero phases"));
  }

  std::printf("noise at the coarsest layers:\n");
  {
    const int its = std::max(1, static_cast<int>(1000 * s.scale));
    for (const auto& sc : scenes) {
      std::printf("  %s\n", sc.name.c_str());
      groups.push_back(
          Group("coarse_noise", sc.name,
                {CoarseNoiseRun("all noise layers", sc, model, its, 0),
                 CoarseNoiseRun("skip noise <= 8^2", sc, model, its, 8),
                 CoarseNoiseRun("skip noise <= 16^2", sc, model, its, 16),
                 CoarseNoiseRun("no noise", sc, model, its, 1 << 30)},
                "mean start, fixed iterations, skipped layers stay zero"));
    }
  }

  std::printf("refinement at the working resolution:\n");
  for (const auto& sc : scenes) {
    std::printf("  %s\n", sc.name.c_str());
    ReconstructOptions o = Scaled(base, s.scale);
    o.init = InitMode::kMean;
    ReconstructOptions polish = o;
    polish.refine_at_working = true;
    ReconstructOptions same = o;
    same.refine_resolutions = {res};
    ReconstructOptions twice = o;
    twice.refine_resolutions = {2 * res};
    groups.push_back(Group(
        "refinement", sc.name,
        {Run("no refinement", sc, o, model, false, s.threads),
         Run("refine_resolutions {working}", sc, same, model, false, s.threads),
         Run("polish at working", sc, polish, model, false, s.threads),
         Run("refine to 2x working", sc, twice, model, false, s.threads)},
        "the engine already skips a refinement stage at the working "
        "resolution; errors of the 2x stage are measured at 2x"));
  }

#ifdef MG_BENCH_IO
  std::printf("registration of a registered capture:\n");
  {
    auto reg = MeasureRegistration(out_dir + "/registration");
    groups.push_back(reg.ok() ? *reg
                              : Group("registration", "synthetic", {},
                                      reg.status().ToString()));
  }
#endif

  std::string list = "[";
  for (size_t i = 0; i < groups.size(); ++i)
    list += (i ? ",\n" : "") + groups[i];
  JsonObject out;
  out.Add("model", note)
      .Add("scale", s.scale)
      .Add("resolution", res)
      .Raw("skips", list + "]");
  std::ofstream f(out_dir + "/skips.json");
  f << out.str() << "\n";
  if (!f) return InternalError("cannot write " + out_dir + "/skips.json");
  return OkStatus();
}

}  // namespace mg::bench
