#include "core/engine/optim/reconstruct.h"

#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <memory>

#include "core/engine/catch_all.h"
#include "core/engine/device.h"
#include "core/engine/flash_renderer.h"
#include "core/engine/json_writer.h"
#include "core/engine/optim/fit_checkpoint.h"
#include "core/engine/optim/image_loss.h"
#include "core/engine/optim/latent_problem.h"
#include "core/engine/optim/pixel_maps.h"
#include "core/engine/optim/starts.h"
#include "core/engine/optim/validation_views.h"
#include "core/engine/svbrdf_maps.h"

namespace mg {

namespace {

// Steps between reads of the losses on a GPU (FitSettings::read_every):
// events and the stop test lag by at most this many steps, about a second.
constexpr int kDeviceReadEvery = 10;

// The runner's state: the plan, where the job's maps and starts are, and
// the light the chosen start carries.
struct Job {
  const Capture& fit;  // views the maps are fitted to
  const ReconstructOptions& options;
  const ReconstructionPlan& plan;
  FitContext ctx;
  ReconstructResult result;
  Lighting lighting;               // the fit's, with the carried light power
  std::vector<LatentStart> carry;  // a trial's winner, for "winner"
  torch::Tensor maps;              // [1,9,R,R] the latest stage's
  torch::TensorOptions opts;       // float32 on the job's device
};

FitSettings SettingsFor(const Job& job, const PlanStage& st) {
  const auto& o = job.options;
  FitSettings s;
  s.stage = st.name;
  s.resolution = st.resolution;
  s.iterations = st.stop.max_steps;
  s.adaptive = st.stop.adaptive;
  s.min_iterations = st.stop.min_steps;
  s.rel_tolerance = st.stop.rel_tolerance;
  s.window = st.stop.window;
  s.stop_on_validation = st.stop.validation_views > 0;
  s.patience = st.stop.patience;
  s.plateau_halvings = st.stop.plateau_halvings;
  s.halving_patience = st.stop.halving_patience;
  s.last_after_halvings = st.stop.last_after_halvings;
  s.lr = st.lr;
  s.lr_decay = st.lr_decay;
  s.lr_final = st.lr_final;
  s.warmup_steps = st.warmup_steps;
  s.noise_lr_scale = st.noise_lr_scale;
  s.optimizer = st.optimizer;
  s.adam_beta1 = st.adam_beta1;
  s.schedule = st.schedule;
  s.phase_steps = o.phase_steps;
  s.grad_clip = o.grad_clip;
  s.max_nonfinite_retries = o.max_nonfinite_retries;
  s.deadline_s = o.time_budget_s;
  // The main fit and each refinement resume from their own file (a refined
  // resolution's maps are other variables); trials and polish are short.
  if (!o.checkpoint_path.empty() && st.kind == StageKind::kMainFit) {
    s.checkpoint_path = o.checkpoint_path;
  } else if (!o.checkpoint_path.empty() && st.kind == StageKind::kRefine) {
    s.checkpoint_path = RefineCheckpointPath(o.checkpoint_path, st.resolution);
  }
  s.checkpoint_every = o.checkpoint_every;
  s.read_every = o.host_read_every > 0 ? o.host_read_every
                 : o.device.is_cpu()   ? 1
                                       : kDeviceReadEvery;
  return s;
}

// Planned work from stage `next` on, on top of what is done: the ETA
// follows stages that stopped early.
void Replan(Job& job, size_t next) {
  auto& w = job.ctx.work;
  for (int k = 0; k < 2; ++k) w.planned[k] = w.done[k];
  const auto& stages = job.plan.stages;
  for (size_t i = next; i < stages.size(); ++i)
    w.planned[int(stages[i].variables)] +=
        stages[i].Work(job.plan.working_resolution);
}

// The stage's starts as its step events will name them.
std::string StartLabel(const Job& job, const PlanStage& st) {
  if (st.kind == StageKind::kPolish || st.kind == StageKind::kRefine)
    return job.result.start;
  std::string label;
  for (const auto& name : st.starts) {
    if (name == "winner") {
      for (const auto& c : job.carry)
        label += (label.empty() ? "" : "+") + c.name;
    } else {
      label += (label.empty() ? "" : "+") + name;
    }
  }
  return label;
}

void Announce(Job& job, const PlanStage& st) {
  if (!job.ctx.progress) return;
  ProgressEvent ev;
  ev.kind = ProgressKind::kStage;
  ev.stage = st.name;
  ev.start = StartLabel(job, st);
  ev.resolution = st.resolution;
  ev.budget = st.stop.max_steps;
  ev.eta_seconds = job.ctx.work.RemainingSeconds();
  ev.message = std::to_string(st.batch()) + " start(s) at " +
               std::to_string(st.resolution) + "x" +
               std::to_string(st.resolution);
  job.ctx.progress->OnProgress(ev);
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

// Per-pixel fit of `init` [1,9,R,R] against `targets` [N,3,R,R] under the
// job's (carried) light.
StatusOr<torch::Tensor> FitPixels(Job& job, const PlanStage& st,
                                  const torch::Tensor& init,
                                  const torch::Tensor& targets,
                                  FitOutcome* outcome) {
  const int64_t res = init.size(-1);
  FlashRenderer renderer(job.lighting, res, init.options());
  ImageLossOptions lo;
  lo.black_leak = st.loss.black_leak;
  ImageLoss loss(targets, nullptr, lo);
  PixelMaps pixels(init, st.pixel_param);
  FitProblem problem;
  problem.groups.push_back({"pixels", {pixels.variable()}, {Phase::kPixels}});
  problem.single_phase = Phase::kPixels;
  problem.work = WorkKind::kPixels;
  const bool priors = st.loss.pixel_priors;
  const double normal_w = job.options.pixel_normal_prior;
  const double smooth_w = job.options.pixel_smoothness;
  problem.evaluate = [&](Phase phase) {
    auto maps = pixels.Encoded();
    LossTerms t = loss(renderer.RenderLinear(maps), phase);
    if (priors) t.total = t.total + PixelPriors(maps, normal_w, smooth_w);
    return t;
  };
  problem.maps = [&] { return pixels.Encoded(); };
  FitSettings s = SettingsFor(job, st);
  s.start = job.result.start;
  MG_ASSIGN_OR_RETURN(FitOutcome out, RunFit(problem, s, job.ctx));
  if (outcome) *outcome = out;
  torch::NoGradGuard no_grad;
  return pixels.Encoded().detach();
}

void KeepMainOutcome(Job& job, const FitOutcome& out, size_t best) {
  job.result.iterations = out.iterations;
  job.result.best_iteration = out.best_iteration;
  job.result.final_mse = out.mse[best];
  job.result.final_vgg = out.vgg[best];
  job.result.final_total = out.total[best];
}

Status RunPixelMain(Job& job, const PlanStage& st,
                    const torch::Tensor& targets) {
  const int64_t res = st.resolution;
  const auto& opts = job.opts;
  job.result.start = st.starts[0];
  auto init = st.starts[0] == "random" ? PixelMaps::RandomInit(res, opts)
              : st.pixel_param == PixelParam::kDirect
                  ? PixelMaps::ConstInit(res, opts)
                  : PixelMaps::BroadConstInit(res, opts);
  FitOutcome out;
  MG_ASSIGN_OR_RETURN(job.maps, FitPixels(job, st, init, targets, &out));
  KeepMainOutcome(job, out, 0);
  job.result.final_vgg = 0;
  return OkStatus();
}

// The latent fit's shared pieces at the generator's size: renderer and
// loss of the views it fits, and the views its main fit stops on.
struct LatentScene {
  FlashRenderer renderer;
  ImageLoss loss;
  std::unique_ptr<ValidationViews> validation;  // null: none split off
};

StatusOr<LatentStart> StartNamed(const std::string& name, Job& job,
                                 const Model& model) {
  if (name == "mean") return MeanStart(model);
  if (name == "random") return RandomStart(model);
  if (name == "specular") return SpecularStart(model, job.options.cache_dir);
  return InternalError("plan names an unknown start '" + name + "'");
}

StatusOr<std::vector<LatentStart>> StartsFor(const PlanStage& st, Job& job,
                                             const Model& model) {
  std::vector<LatentStart> starts;
  for (const auto& name : st.starts) {
    if (name == "winner") {
      starts.insert(starts.end(), job.carry.begin(), job.carry.end());
    } else {
      MG_ASSIGN_OR_RETURN(LatentStart s, StartNamed(name, job, model));
      starts.push_back(std::move(s));
    }
  }
  return starts;
}

// Public "auto": the last trial step's MSE, taken before its step.
double LastTrialMse(const std::vector<LossRecord>& history,
                    const std::string& start) {
  for (auto it = history.rbegin(); it != history.rend(); ++it)
    if (it->stage == stage::kTrial && it->start == start) return it->mse;
  return INFINITY;
}

Status RunLatentStage(Job& job, const PlanStage& st, const Model& model,
                      LatentScene& scene) {
  MG_ASSIGN_OR_RETURN(std::vector<LatentStart> starts,
                      StartsFor(st, job, model));
  LatentProblem problem(
      *model.generator, scene.renderer, scene.loss, starts,
      scene.renderer.light_power(), job.options.optimize_light,
      st.kind == StageKind::kMainFit ? scene.validation.get() : nullptr);
  FitSettings s = SettingsFor(job, st);
  s.start = problem.start_names();
  MG_ASSIGN_OR_RETURN(FitOutcome out, RunFit(problem.problem(), s, job.ctx));
  size_t best = 0;
  if (st.kind == StageKind::kTrial) {
    job.result.trial_iterations = out.iterations;
    if (st.winner == TrialWinner::kLastMseRestarts) {
      // Ties go to the later (specular) start, as the public code.
      double best_mse = INFINITY;
      for (size_t b = 0; b < starts.size(); ++b) {
        const double mse = LastTrialMse(job.result.history, starts[b].name);
        if (mse <= best_mse) best_mse = mse, best = b;
      }
      job.carry = {starts[best]};  // reloaded fresh: trial results dropped
    } else {
      for (size_t b = 1; b < out.total.size(); ++b)
        if (out.total[b] < out.total[best]) best = b;
      job.carry = {problem.Extract(best)};  // continue where it is
    }
    return OkStatus();
  }
  for (size_t b = 1; b < out.total.size(); ++b)
    if (out.total[b] < out.total[best]) best = b;
  job.result.start = starts[best].name;
  KeepMainOutcome(job, out, best);
  // The winner's light (optimised or carried) renders everything after.
  job.lighting.light_power =
      problem.LightPower(best).to(torch::kFloat64).cpu().clone();
  torch::NoGradGuard no_grad;
  job.maps = problem.Maps().narrow(0, best, 1).detach().clone();
  return OkStatus();
}

// Maps [1,9,r,r] -> [1,9,R,R] for a refinement stage: bicubic in float, or
// the public hand-off (8-bit floor as its PNGs, Lanczos-4 in 8 bits); then
// the normals' xy renormalised as the public loader does.
torch::Tensor UpsampleMaps(const torch::Tensor& maps, int resolution,
                           bool public_handoff) {
  torch::NoGradGuard no_grad;
  torch::Tensor up;
  if (public_handoff) {
    auto v = ((maps + 1) / 2 * 255).floor().clamp(0, 255) / 255;
    up = ResampleImages(v, resolution, ResampleFilter::kLanczos4Uint8) * 2 - 1;
  } else {
    namespace F = torch::nn::functional;
    up = F::interpolate(maps,
                        F::InterpolateFuncOptions()
                            .size(std::vector<int64_t>{resolution, resolution})
                            .mode(torch::kBicubic)
                            .align_corners(false));
  }
  up = up.clamp(-1, 1);
  auto n = ReconstructNormal(up.narrow(1, channels::kNormal, 2), 0);
  up.narrow(1, channels::kNormal, 2).copy_(n.narrow(1, 0, 2));
  return up;
}

Status RunPixelStage(Job& job, const PlanStage& st,
                     const torch::Tensor& working_targets) {
  const bool same = st.resolution == job.maps.size(-1);
  torch::Tensor init =
      same ? job.maps : UpsampleMaps(job.maps, st.resolution, st.quantise_8bit);
  torch::Tensor targets =
      same ? working_targets
           : ResampleImages(job.fit.images.to(torch::kFloat32), st.resolution,
                            job.plan.target_filter);
  MG_ASSIGN_OR_RETURN(job.maps, FitPixels(job, st, init, targets, nullptr));
  return OkStatus();
}

double Rmse(const torch::Tensor& a, const torch::Tensor& b) {
  return std::sqrt((a - b).pow(2).mean().item<double>());
}

std::vector<double> Values(const torch::Tensor& t) {
  auto c = t.to(torch::kFloat64).cpu().contiguous();
  return {c.data_ptr<double>(), c.data_ptr<double>() + c.numel()};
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
      .Add("best_iteration", r.best_iteration)
      .Add("trial_iterations", r.trial_iterations)
      .Add("seconds", r.seconds)
      .Raw("losses", losses.str())
      .Add("nonfinite_events", r.nonfinite_events)
      .Add("views_fitted", static_cast<int64_t>(job.fit.num_views()))
      .Add("heldout_views", job.options.holdout)
      .Add("light_power", Values(r.light_power));
  if (heldout_rmse >= 0) s.Add("heldout_rmse", heldout_rmse);
  std::vector<int> resolutions;
  for (const auto& st : r.stages) resolutions.push_back(st.resolution);
  s.Add("resolutions", resolutions);
  bool vgg = false;
  for (const auto& st : job.plan.stages) vgg = vgg || st.loss.vgg;
  s.Add("loss", vgg ? "mse+vgg" : "mse only");
  for (const auto& note : job.plan.notes)
    if (note.find("VGG") != std::string::npos) s.Add("note", note);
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
  s.Raw("plan", job.plan.ToJson());
  s.Raw("options", job.options.ToJson());
  return s.str();
}

// The latent stages' scene: the last validation_views of the fitted views
// (the latent main fit's stop rule) are split off the views it fits.
std::unique_ptr<LatentScene> LatentSceneFor(const Job& job, const Model& model,
                                            const torch::Tensor& targets) {
  const ReconstructionPlan& plan = job.plan;
  const PlanStage& first = plan.stages[0];
  int validation = 0;
  for (const auto& st : plan.stages)
    if (st.variables == WorkKind::kLatent && st.kind == StageKind::kMainFit)
      validation = st.stop.validation_views;
  const int64_t n = targets.size(0), fitted = n - validation;
  std::vector<int64_t> fit_idx, val_idx;
  for (int64_t i = 0; i < n; ++i) (i < fitted ? fit_idx : val_idx).push_back(i);
  ImageLossOptions lo;
  lo.vgg_weight = first.loss.vgg_weight;
  lo.weights_wplus = job.options.vgg_layer_weights_w;
  lo.weights_noise = job.options.vgg_layer_weights_n;
  lo.black_leak = first.loss.black_leak;
  lo.vgg_views = first.loss.vgg_views;
  const int64_t res = targets.size(-1);
  auto scene = std::make_unique<LatentScene>(
      LatentScene{FlashRenderer(job.lighting.Select(fit_idx), res, job.opts),
                  ImageLoss(targets.narrow(0, 0, fitted),
                            first.loss.vgg ? model.vgg : nullptr, lo),
                  nullptr});
  if (validation > 0)
    scene->validation = std::make_unique<ValidationViews>(
        job.lighting.Select(val_idx), targets.narrow(0, fitted, validation));
  return scene;
}

StatusOr<ReconstructResult> ReconstructUnguarded(
    const Capture& capture, const Model* model,
    const ReconstructOptions& options, ProgressSink* progress,
    CancelToken* cancel) {
  const int64_t n = capture.num_views();
  if (n < 1 || !capture.images.defined())
    return InvalidArgumentError("capture has no photos");
  if (options.holdout < 0 || options.holdout >= n)
    return InvalidArgumentError("holdout " + std::to_string(options.holdout) +
                                " must leave at least "
                                "one of the " +
                                std::to_string(n) + " photos to fit");
  if (options.device.is_cuda()) PinDeviceNumerics();
  Model on_device;
  if (model && model->device() != options.device) {
    on_device = model->On(options.device);
    model = &on_device;
  }
  MG_ASSIGN_OR_RETURN(const ReconstructionPlan plan,
                      BuildPlan(options, FactsFor(capture, model, options)));
  torch::manual_seed(options.seed);

  std::vector<int64_t> fit_idx, held_idx;
  for (int64_t i = 0; i < n; ++i)
    (i < n - options.holdout ? fit_idx : held_idx).push_back(i);
  Capture fit = capture.Select(fit_idx);
  fit.images = fit.images.to(options.device);  // the photos' one copy there
  const auto opts =
      torch::TensorOptions().dtype(torch::kFloat32).device(options.device);
  Job job{fit, options, plan, {}, {}, fit.lighting, {}, {}, opts};
  job.ctx.progress = progress;
  job.ctx.cancel = cancel;
  job.ctx.history = &job.result.history;
  job.ctx.job_start = std::chrono::steady_clock::now();
  job.ctx.snapshot = options.snapshot;
  job.ctx.snapshot_every = options.snapshot_every;
  const int res = plan.working_resolution;
  job.ctx.working_resolution = res;
  Replan(job, 0);
  if (progress) {
    ProgressEvent ev;
    ev.kind = ProgressKind::kStage;
    ev.stage = stage::kPrepare;
    ev.resolution = res;
    ev.eta_seconds = job.ctx.work.RemainingSeconds();
    ev.message = "fitting " + std::to_string(fit.num_views()) + " views at " +
                 std::to_string(res) + "x" + std::to_string(res) + ", " +
                 std::to_string(plan.stages.size()) + " stages up to " +
                 std::to_string(plan.final_resolution()) + "x" +
                 std::to_string(plan.final_resolution());
    progress->OnProgress(ev);
  }

  const auto targets =
      ResampleImages(fit.images.to(torch::kFloat32), res, plan.target_filter);
  std::unique_ptr<LatentScene> scene;
  if (plan.method == Method::kMaterialGan)
    scene = LatentSceneFor(job, *model, targets);
  for (size_t i = 0; i < plan.stages.size(); ++i) {
    const PlanStage& st = plan.stages[i];
    Replan(job, i);
    Announce(job, st);
    if (st.variables == WorkKind::kLatent) {
      MG_RETURN_IF_ERROR(RunLatentStage(job, st, *model, *scene));
    } else if (st.kind == StageKind::kMainFit) {
      MG_RETURN_IF_ERROR(RunPixelMain(job, st, targets));
    } else {
      MG_RETURN_IF_ERROR(RunPixelStage(job, st, targets));
    }
    if (st.kind == StageKind::kTrial) continue;
    const int r = static_cast<int>(job.maps.size(-1));
    if (!job.result.stages.empty() && job.result.stages.back().resolution == r)
      job.result.stages.back().maps = job.maps;  // polish replaces
    else
      job.result.stages.push_back({r, job.maps});
  }
  job.result.plan = plan;
  job.result.light_power = job.lighting.light_power.to(torch::kFloat32);

  torch::NoGradGuard no_grad;
  const int final_res = static_cast<int>(job.maps.size(-1));
  FlashRenderer fit_renderer(job.lighting, final_res, opts);
  // The results' one copy back to the host.
  job.result.renders = fit_renderer.Render(job.maps)[0].cpu();
  double heldout = -1;
  if (!held_idx.empty()) {
    Capture held = capture.Select(held_idx);
    held.lighting.light_power = job.lighting.light_power;
    FlashRenderer held_renderer(held.lighting, final_res, opts);
    // Scored against area-resampled photos in every mode, so scores of
    // different plans compare.
    heldout = Rmse(held_renderer.Render(job.maps)[0],
                   ResampleImages(held.images.to(opts), final_res));
  }
  job.result.maps = job.maps.cpu();
  for (auto& stage : job.result.stages) stage.maps = stage.maps.cpu();
  job.result.heldout_rmse = heldout;
  job.result.nonfinite_events = job.ctx.nonfinite_events;
  job.result.seconds = job.ctx.Elapsed();
  job.result.summary_json = Summary(job, model, heldout);
  if (progress) {
    ProgressEvent ev;
    ev.kind = ProgressKind::kDone;
    ev.stage = stage::kDone;
    ev.start = job.result.start;
    ev.iteration = job.result.iterations;
    ev.losses = {{"mse", job.result.final_mse},
                 {"vgg", job.result.final_vgg},
                 {"total", job.result.final_total}};
    ev.summary_json = job.result.summary_json;
    progress->OnProgress(ev);
  }
  return std::move(job.result);
}

}  // namespace

PlanFacts FactsFor(const Capture& capture, const Model* model,
                   const ReconstructOptions& options) {
  PlanFacts f = PlanFactsOf(model);
  f.photos = static_cast<int>(capture.num_views()) - options.holdout;
  f.photo_resolution =
      capture.images.defined() ? static_cast<int>(capture.resolution()) : 0;
  const int working = options.method == Method::kMaterialGan
                          ? f.generator_resolution
                          : options.working_resolution;
  if (options.method == Method::kMaterialGan && f.has_generator &&
      capture.images.defined() && f.photos > 0) {
    std::vector<int64_t> idx;
    for (int i = 0; i < f.photos; ++i) idx.push_back(i);
    auto photos = capture.images.index_select(
        0, torch::tensor(idx, capture.images.options().dtype(torch::kLong)));
    f.highlights = ShowsHighlights(
        ResampleImages(photos.to(torch::kFloat32), working,
                       options.public_mode ? ResampleFilter::kLanczos4Uint8
                                           : ResampleFilter::kArea));
  }
  return f;
}

std::string ReconstructOptions::ToJson() const {
  JsonObject j;
  j.Add("method", MethodName(method))
      .Add("init", InitModeName(init))
      .Add("optimizer", OptimizerName(optimizer))
      .Add("schedule", ScheduleName(schedule))
      .Add("phase_steps", phase_steps)
      .Add("iterations", iterations)
      .Add("min_iterations", min_iterations)
      .Add("max_iterations", max_iterations)
      .Add("rel_tolerance", rel_tolerance)
      .Add("window", window)
      .Add("expected_iterations", expected_iterations)
      .Add("time_budget_s", time_budget_s)
      .Add("lr", lr)
      .Add("adam_beta1", adam_beta1)
      .Add("lr_decay", LrDecayName(lr_decay))
      .Add("lr_final", lr_final)
      .Add("warmup_steps", warmup_steps)
      .Add("noise_lr_scale", noise_lr_scale)
      .Add("vgg_weight", vgg_weight)
      .Add("vgg_layer_weights_w", vgg_layer_weights_w)
      .Add("vgg_layer_weights_n", vgg_layer_weights_n)
      .Add("vgg_views", vgg_views)
      .Add("trial_iterations", trial_iterations)
      .Add("working_resolution", working_resolution)
      .Add("refine_resolutions", refine_resolutions)
      .Add("output_resolution", output_resolution)
      .Add("refine_iterations", refine_iterations)
      .Add("refine_lr", refine_lr)
      .Add("pixel_normal_prior", pixel_normal_prior)
      .Add("pixel_smoothness", pixel_smoothness)
      .Add("pixel_lr", pixel_lr)
      .Add("optimize_light", optimize_light)
      .Add("grad_clip", grad_clip)
      .Add("holdout", holdout)
      .Add("validation_views", validation_views)
      .Add("validation_min_iterations", validation_min_iterations)
      .Add("validation_tolerance", validation_tolerance)
      .Add("validation_patience", validation_patience)
      .Add("validation_least_patience", validation_least_patience)
      .Add("validation_halvings", validation_halvings)
      .Add("validation_halving_patience", validation_halving_patience)
      .Add("validation_last_after_halvings", validation_last_after_halvings)
      .Add("validation_expected_iterations", validation_expected_iterations)
      .Add("seed", static_cast<int64_t>(seed))
      .Add("public_mode", public_mode)
      .Add("device", device.str())
      .Add("host_read_every", host_read_every);
  return j.str();
}

StatusOr<ReconstructResult> Reconstruct(const Capture& capture,
                                        const Model* model,
                                        const ReconstructOptions& options,
                                        ProgressSink* progress,
                                        CancelToken* cancel) {
  return CatchAll("reconstruct", [&] {
    return ReconstructUnguarded(capture, model, options, progress, cancel);
  });
}

}  // namespace mg
