#include "core/engine/optim/reconstruct.h"

#include <torch/torch.h>

#include <chrono>
#include <cmath>

#include "core/engine/flash_renderer.h"
#include "core/engine/json_writer.h"
#include "core/engine/optim/fit_loop.h"
#include "core/engine/optim/image_loss.h"
#include "core/engine/optim/latent_problem.h"
#include "core/engine/optim/pixel_maps.h"
#include "core/engine/optim/starts.h"
#include "core/engine/svbrdf_maps.h"

namespace mg {

namespace {

// Leak under the black clamp for the project's own modes (see ImageLoss).
constexpr double kBlackLeak = 0.01;

struct Job {
  const Capture& fit;  // views the maps are fitted to
  const ReconstructOptions& options;
  FitContext ctx;
  ReconstructResult result;
};

FitSettings BaseSettings(const ReconstructOptions& o, const std::string& stage,
                         int resolution) {
  FitSettings s;
  s.stage = stage;
  s.resolution = resolution;
  s.lr = o.lr;
  s.optimizer = o.optimizer;
  s.schedule = o.schedule;
  s.phase_steps = o.phase_steps;
  s.grad_clip = o.grad_clip;
  s.max_nonfinite_retries = o.max_nonfinite_retries;
  s.deadline_s = o.time_budget_s;
  return s;
}

// Main-run settings: a fixed count, or adaptive stopping up to the max.
FitSettings MainSettings(const ReconstructOptions& o, const std::string& stage,
                         int resolution) {
  FitSettings s = BaseSettings(o, stage, resolution);
  s.adaptive = o.iterations <= 0;
  s.iterations = s.adaptive ? o.max_iterations : o.iterations;
  s.min_iterations = o.min_iterations;
  s.rel_tolerance = o.rel_tolerance;
  s.window = o.window;
  s.checkpoint_path = o.checkpoint_path;
  s.checkpoint_every = o.checkpoint_every;
  return s;
}

int MainBudget(const ReconstructOptions& o) {
  return o.iterations > 0 ? o.iterations : o.max_iterations;
}

// Flat-normal prior and total variation of encoded maps [1,9,R,R] -> [1].
torch::Tensor PixelPriors(const torch::Tensor& maps, double normal_w,
                          double smooth_w) {
  auto xy = maps.narrow(1, channels::kNormal, 2);
  auto prior = normal_w * xy.pow(2).mean();
  auto dx = (maps.narrow(3, 1, maps.size(3) - 1) -
             maps.narrow(3, 0, maps.size(3) - 1))
                .abs()
                .mean();
  auto dy = (maps.narrow(2, 1, maps.size(2) - 1) -
             maps.narrow(2, 0, maps.size(2) - 1))
                .abs()
                .mean();
  return (prior + smooth_w * (dx + dy)).view({1});
}

// Per-pixel fit of `init` [1,9,R,R] against `targets` [N,3,R,R].
StatusOr<torch::Tensor> FitPixels(Job& job, const torch::Tensor& init,
                                  const torch::Tensor& targets,
                                  const FitSettings& settings,
                                  PixelParam param) {
  const int64_t res = init.size(-1);
  FlashRenderer renderer(job.fit.lighting, res, init.options());
  ImageLossOptions lo;
  lo.black_leak = param == PixelParam::kBounded ? kBlackLeak : 0;
  ImageLoss loss(targets, nullptr, lo);
  PixelMaps pixels(init, param);
  FitProblem problem;
  problem.groups.push_back({"pixels", {pixels.variable()}, {Phase::kPixels}});
  problem.single_phase = Phase::kPixels;
  const bool priors = param == PixelParam::kBounded;
  const double normal_w = job.options.pixel_normal_prior;
  const double smooth_w = job.options.pixel_smoothness;
  problem.evaluate = [&](Phase phase) {
    auto maps = pixels.Encoded();
    LossTerms t = loss(renderer.RenderLinear(maps), phase);
    if (priors) t.total = t.total + PixelPriors(maps, normal_w, smooth_w);
    return t;
  };
  problem.maps = [&] { return pixels.Encoded(); };
  MG_ASSIGN_OR_RETURN(FitOutcome out, RunFit(problem, settings, job.ctx));
  job.result.final_mse = out.mse[0];
  job.result.final_vgg = 0;
  job.result.final_total = out.total[0];
  job.result.iterations = out.iterations;
  torch::NoGradGuard no_grad;
  return pixels.Encoded().detach();
}

StatusOr<torch::Tensor> RunPerPixel(Job& job, const torch::Tensor& targets) {
  const auto& o = job.options;
  const int64_t res = targets.size(-1);
  auto opts = torch::TensorOptions().dtype(torch::kFloat32);
  const bool random = o.init == InitMode::kRandom;
  job.result.start = random ? "random" : "const";
  auto init = random          ? PixelMaps::RandomInit(res, opts)
              : o.public_mode ? PixelMaps::ConstInit(res, opts)
                              : PixelMaps::BroadConstInit(res, opts);
  FitSettings s = MainSettings(o, "optimise", static_cast<int>(res));
  s.start = job.result.start;
  s.lr = o.public_mode ? o.refine_lr : o.pixel_lr;
  return FitPixels(job, init, targets, s,
                   o.public_mode ? PixelParam::kDirect : PixelParam::kBounded);
}

// Runs `starts` as one batch; returns each start's final total loss and the
// problem (for extracting the variables).
struct LatentRun {
  std::unique_ptr<LatentProblem> problem;
  FitOutcome outcome;
};

StatusOr<LatentRun> RunLatent(Job& job, const Model& model,
                              const FlashRenderer& renderer,
                              const ImageLoss& loss,
                              const std::vector<LatentStart>& starts,
                              FitSettings settings) {
  LatentRun run;
  run.problem = std::make_unique<LatentProblem>(
      *model.generator, renderer, loss, starts, renderer.light_power(),
      job.options.optimize_light);
  settings.start = run.problem->start_names();
  MG_ASSIGN_OR_RETURN(run.outcome,
                      RunFit(run.problem->problem(), settings, job.ctx));
  return run;
}

// Public "auto": the last trial iteration's MSE, taken before its step.
double LastTrialMse(const std::vector<LossRecord>& history,
                    const std::string& start) {
  for (auto it = history.rbegin(); it != history.rend(); ++it)
    if (it->stage == "trial" && it->start == start) return it->mse;
  return INFINITY;
}

StatusOr<torch::Tensor> RunMaterialGan(Job& job, const Model& model,
                                       const torch::Tensor& targets) {
  const auto& o = job.options;
  const int res = model.generator->architecture().resolution;
  FlashRenderer renderer(job.fit.lighting, res, torch::kFloat32);
  ImageLossOptions lo;
  lo.vgg_weight = o.vgg_weight;
  lo.weights_wplus = o.vgg_layer_weights_w;
  lo.weights_noise = o.vgg_layer_weights_n;
  lo.black_leak = o.public_mode ? 0 : kBlackLeak;
  lo.vgg_views = o.public_mode ? 0 : o.vgg_views;
  ImageLoss loss(targets, model.vgg, lo);

  InitMode mode = o.init;
  const bool highlights = ShowsHighlights(targets);
  if (mode == InitMode::kAdaptive && !highlights) mode = InitMode::kMean;

  std::vector<LatentStart> starts;
  if (mode == InitMode::kRandom) {
    starts.push_back(RandomStart(model));
  } else {
    if (mode != InitMode::kSpecular) starts.push_back(MeanStart(model));
    if (mode != InitMode::kMean) {
      MG_ASSIGN_OR_RETURN(LatentStart spec, SpecularStart(model, o.cache_dir));
      starts.push_back(std::move(spec));
    }
  }

  LatentStart chosen = starts[0];
  torch::Tensor light = renderer.light_power();
  if (mode == InitMode::kPublic || mode == InitMode::kAdaptive) {
    FitSettings trial = BaseSettings(o, "trial", res);
    trial.iterations = o.trial_iterations;
    MG_ASSIGN_OR_RETURN(LatentRun race,
                        RunLatent(job, model, renderer, loss, starts, trial));
    job.result.trial_iterations = race.outcome.iterations;
    int64_t winner;
    if (mode == InitMode::kPublic) {
      const double dif = LastTrialMse(job.result.history, starts[0].name);
      const double spe = LastTrialMse(job.result.history, starts[1].name);
      winner = dif < spe ? 0 : 1;  // ties go to the specular start
      chosen = starts[winner];     // reloaded fresh: trial results dropped
    } else {
      winner = race.outcome.total[0] <= race.outcome.total[1] ? 0 : 1;
      chosen = race.problem->Extract(winner);  // continue the winner
      light = race.problem->LightPower(winner);
    }
    starts = {chosen};
  }
  FitSettings main = MainSettings(o, "optimise", res);
  MG_ASSIGN_OR_RETURN(LatentRun run,
                      RunLatent(job, model, renderer, loss, starts, main));
  int64_t best = 0;
  for (size_t b = 1; b < run.outcome.total.size(); ++b)
    if (run.outcome.total[b] < run.outcome.total[best]) best = b;
  job.result.start = starts[best].name;
  job.result.iterations = run.outcome.iterations;
  job.result.final_mse = run.outcome.mse[best];
  job.result.final_vgg = run.outcome.vgg[best];
  job.result.final_total = run.outcome.total[best];
  torch::NoGradGuard no_grad;
  return run.problem->Maps().narrow(0, best, 1).detach().clone();
}

// Refinement stage: upsample in float (8-bit quantised first in public
// mode), then plain per-pixel Adam with MSE only, as the public stages.
StatusOr<torch::Tensor> Refine(Job& job, const torch::Tensor& maps,
                               int resolution) {
  const auto& o = job.options;
  torch::Tensor src = maps;
  if (o.public_mode) src = (((src + 1) / 2 * 255).floor() / 255) * 2 - 1;
  namespace F = torch::nn::functional;
  auto up = F::interpolate(
      src, F::InterpolateFuncOptions()
               .size(std::vector<int64_t>{resolution, resolution})
               .mode(torch::kBicubic)
               .align_corners(false));
  {
    // Renormalise the normals' xy as the public loader does.
    torch::NoGradGuard no_grad;
    up = up.clamp(-1, 1);
    auto n = ReconstructNormal(up.narrow(1, channels::kNormal, 2), 0);
    up.narrow(1, channels::kNormal, 2).copy_(n.narrow(1, 0, 2));
  }
  auto targets = ResampleImages(job.fit.images, resolution);
  FitSettings s = BaseSettings(o, "refine", resolution);
  s.start = job.result.start;
  s.iterations = o.refine_iterations;
  s.lr = o.refine_lr;
  s.optimizer = OptimizerMode::kAdam;
  const int iterations = job.result.iterations;
  const double mse = job.result.final_mse, vgg = job.result.final_vgg,
               total = job.result.final_total;
  MG_ASSIGN_OR_RETURN(auto refined,
                      FitPixels(job, up, targets, s, PixelParam::kDirect));
  // The summary's iterations and losses describe the main run; refinement
  // stages are in the history.
  job.result.iterations = iterations;
  job.result.final_mse = mse, job.result.final_vgg = vgg,
  job.result.final_total = total;
  return refined;
}

double Rmse(const torch::Tensor& a, const torch::Tensor& b) {
  return std::sqrt((a - b).pow(2).mean().item<double>());
}

std::string MethodName(Method m) {
  return m == Method::kPerPixel ? "perpixel" : "materialgan";
}

std::string Summary(const Job& job, const Model* model, double heldout_rmse) {
  const auto& r = job.result;
  JsonObject losses;
  losses.Add("mse", r.final_mse)
      .Add("vgg", r.final_vgg)
      .Add("total", r.final_total);
  JsonObject s;
  s.Add("method", MethodName(job.options.method))
      .Add("start", r.start)
      .Add("iterations", r.iterations)
      .Add("trial_iterations", r.trial_iterations)
      .Add("seconds", r.seconds)
      .Raw("losses", losses.str())
      .Add("nonfinite_events", r.nonfinite_events)
      .Add("views_fitted", static_cast<int64_t>(job.fit.num_views()))
      .Add("heldout_views", job.options.holdout);
  if (heldout_rmse >= 0) s.Add("heldout_rmse", heldout_rmse);
  std::vector<int> resolutions;
  for (const auto& st : r.stages) resolutions.push_back(st.resolution);
  s.Add("resolutions", resolutions);
  bool vgg = model && model->vgg && job.options.vgg_weight > 0 &&
             job.options.method == Method::kMaterialGan;
  s.Add("loss", vgg ? "mse+vgg" : "mse only");
  if (job.options.method == Method::kMaterialGan && !vgg)
    s.Add("note", "no VGG-19 weights in the model directory: MSE only");
  if (model) {
    std::string files = "[";
    for (const auto& m : model->manifest) {
      JsonObject e;
      e.Add("role", m.role)
          .Add("path", m.path)
          .Add("bytes", m.bytes)
          .Add("sha256", m.sha256);
      files += (files.size() > 1 ? "," : "") + e.str();
    }
    s.Raw("model", files + "]");
  }
  s.Raw("options", job.options.ToJson());
  return s.str();
}

}  // namespace

std::string ReconstructOptions::ToJson() const {
  static const char* kInit[] = {"adaptive", "paper",  "public", "mean",
                                "specular", "random", "const"};
  static const char* kSchedule[] = {"alternate", "sequential", "joint"};
  JsonObject j;
  j.Add("method", MethodName(method))
      .Add("init", kInit[static_cast<int>(init)])
      .Add("optimizer", optimizer == OptimizerMode::kAdam ? "adam" : "public")
      .Add("schedule", kSchedule[static_cast<int>(schedule)])
      .Add("phase_steps", phase_steps)
      .Add("iterations", iterations)
      .Add("min_iterations", min_iterations)
      .Add("max_iterations", max_iterations)
      .Add("rel_tolerance", rel_tolerance)
      .Add("window", window)
      .Add("time_budget_s", time_budget_s)
      .Add("lr", lr)
      .Add("vgg_weight", vgg_weight)
      .Add("vgg_layer_weights_w", vgg_layer_weights_w)
      .Add("vgg_layer_weights_n", vgg_layer_weights_n)
      .Add("vgg_views", vgg_views)
      .Add("trial_iterations", trial_iterations)
      .Add("working_resolution", working_resolution)
      .Add("refine_resolutions", refine_resolutions)
      .Add("refine_iterations", refine_iterations)
      .Add("refine_lr", refine_lr)
      .Add("pixel_normal_prior", pixel_normal_prior)
      .Add("pixel_smoothness", pixel_smoothness)
      .Add("pixel_lr", pixel_lr)
      .Add("optimize_light", optimize_light)
      .Add("grad_clip", grad_clip)
      .Add("holdout", holdout)
      .Add("seed", static_cast<int64_t>(seed))
      .Add("public_mode", public_mode);
  return j.str();
}

StatusOr<ReconstructResult> Reconstruct(const Capture& capture,
                                        const Model* model,
                                        const ReconstructOptions& options,
                                        ProgressSink* progress,
                                        CancelToken* cancel) {
  const int64_t n = capture.num_views();
  if (n < 1 || !capture.images.defined())
    return InvalidArgumentError("capture has no photos");
  if (options.holdout < 0 || options.holdout >= n)
    return InvalidArgumentError("holdout " + std::to_string(options.holdout) +
                                " must leave at least "
                                "one of the " +
                                std::to_string(n) + " photos to fit");
  if (options.method == Method::kMaterialGan && (!model || !model->generator))
    return FailedPreconditionError(
        "method materialgan needs a model (--model DIR with materialgan.pth); "
        "use method perpixel to run without one");
  torch::manual_seed(options.seed);

  std::vector<int64_t> fit_idx, held_idx;
  for (int64_t i = 0; i < n; ++i)
    (i < n - options.holdout ? fit_idx : held_idx).push_back(i);
  const Capture fit = capture.Select(fit_idx);
  Job job{fit, options, {}, {}};
  job.ctx.progress = progress;
  job.ctx.cancel = cancel;
  job.ctx.history = &job.result.history;
  job.ctx.job_start = std::chrono::steady_clock::now();
  job.ctx.snapshot = options.snapshot;
  job.ctx.snapshot_every = options.snapshot_every;
  const int res = options.method == Method::kMaterialGan
                      ? model->generator->architecture().resolution
                      : options.working_resolution;
  // Planned work for the ETA (FitContext): trials run both starts batched,
  // paper runs them to the end, refinement costs grow with the pixels.
  const bool latent = options.method == Method::kMaterialGan;
  double planned = MainBudget(options);
  if (latent && options.init == InitMode::kPaper) planned *= 2;
  if (latent && options.init != InitMode::kMean &&
      options.init != InitMode::kSpecular && options.init != InitMode::kPaper)
    planned += 2.0 * options.trial_iterations;
  for (int r : options.refine_resolutions)
    planned +=
        options.refine_iterations * (double(r) / res) * (r / double(res));
  job.ctx.planned_work = planned;
  job.ctx.working_resolution = res;
  if (progress) {
    ProgressEvent ev;
    ev.stage = "prepare";
    ev.resolution = res;
    ev.budget = static_cast<int>(planned);
    ev.message = "fitting " + std::to_string(fit.num_views()) + " views at " +
                 std::to_string(res) + "x" + std::to_string(res);
    progress->OnProgress(ev);
  }

  auto targets = ResampleImages(fit.images.to(torch::kFloat32), res);
  torch::Tensor maps;
  if (options.method == Method::kPerPixel) {
    MG_ASSIGN_OR_RETURN(maps, RunPerPixel(job, targets));
  } else {
    MG_ASSIGN_OR_RETURN(maps, RunMaterialGan(job, *model, targets));
  }
  if (options.refine_at_working) {
    FitSettings s = BaseSettings(options, "polish", res);
    s.start = job.result.start;
    s.iterations = options.refine_iterations;
    s.lr = options.refine_lr;
    MG_ASSIGN_OR_RETURN(maps,
                        FitPixels(job, maps, targets, s, PixelParam::kBounded));
  }
  job.result.stages.push_back({res, maps});
  for (int r : options.refine_resolutions) {
    if (r <= job.result.stages.back().resolution) continue;
    MG_ASSIGN_OR_RETURN(maps, Refine(job, maps, r));
    job.result.stages.push_back({r, maps});
  }
  job.result.maps = maps;

  torch::NoGradGuard no_grad;
  const int final_res = static_cast<int>(maps.size(-1));
  FlashRenderer fit_renderer(fit.lighting, final_res, torch::kFloat32);
  job.result.renders = fit_renderer.Render(maps)[0];
  double heldout = -1;
  if (!held_idx.empty()) {
    const Capture held = capture.Select(held_idx);
    FlashRenderer held_renderer(held.lighting, final_res, torch::kFloat32);
    heldout = Rmse(held_renderer.Render(maps)[0],
                   ResampleImages(held.images.to(torch::kFloat32), final_res));
  }
  job.result.heldout_rmse = heldout;
  job.result.nonfinite_events = job.ctx.nonfinite_events;
  job.result.seconds = job.ctx.Elapsed();
  job.result.summary_json = Summary(job, model, heldout);
  if (progress) {
    ProgressEvent ev;
    ev.stage = "done";
    ev.start = job.result.start;
    ev.iteration = job.result.iterations;
    ev.losses = {{"mse", job.result.final_mse},
                 {"vgg", job.result.final_vgg},
                 {"total", job.result.final_total}};
    ev.message = job.result.summary_json;
    progress->OnProgress(ev);
  }
  return std::move(job.result);
}

}  // namespace mg
