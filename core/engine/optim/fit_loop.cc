#include "core/engine/optim/fit_loop.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/engine/optim/fit_checkpoint.h"
#include "core/engine/optim/fit_record.h"
#include "core/engine/optim/fit_stop.h"

namespace mg {

namespace {

using Clock = std::chrono::steady_clock;
// A checkpoint at least this often as well as every `checkpoint_every`
// steps: slow steps (refinement at 1024^2) would otherwise leave a server
// killed now and then without progress to resume, and quarantined
// (server/jobs/quarantine.h).
constexpr double kMaxSecondsBetweenCheckpoints = 5;
constexpr char kNoiseGroup[] = "noise";  // latent_problem.cc's group name

std::vector<std::string> SplitStarts(const std::string& starts, int64_t n) {
  std::vector<std::string> out;
  std::stringstream ss(starts);
  std::string item;
  while (std::getline(ss, item, '+')) out.push_back(item);
  while (static_cast<int64_t>(out.size()) < n) out.push_back(starts);
  out.resize(n);
  return out;
}

bool Active(const VariableGroup& g, Phase phase) {
  if (phase == Phase::kJoint) return true;
  return std::find(g.phases.begin(), g.phases.end(), phase) != g.phases.end();
}

bool AllFinite(const torch::Tensor& t) {
  return t.defined() ? torch::isfinite(t).all().item<bool>() : true;
}

// The state a non-finite step rolls back to: the variables and Adam
// moments before the last good step.
struct GoodState {
  std::vector<torch::Tensor> variables;
  std::vector<std::vector<torch::Tensor>> adams;

  void Save(const FitProblem& p, const std::vector<AdamGroup>& a) {
    variables = SnapshotVariables(p);
    adams.clear();
    for (const auto& g : a) adams.push_back(g.State());
  }
};

// Evaluates, back-propagates and, when loss and active gradients are
// finite, steps the active groups (the state before the step kept in
// `good`). Returns false, stepping nothing, on a non-finite loss/gradient.
bool GuardedStep(FitProblem& problem, Phase phase, int i, const FitSettings& s,
                 std::vector<AdamGroup>& adams, GoodState& good,
                 FitContext& ctx, LossTerms& terms) {
  for (auto& g : problem.groups)
    for (auto& t : g.tensors)
      if (t.grad().defined()) t.mutable_grad().zero_();
  terms = problem.evaluate(phase);
  torch::Tensor loss = terms.total.sum();
  auto poison = std::find(ctx.inject_nan_at.begin(), ctx.inject_nan_at.end(),
                          ctx.done_steps);
  if (poison != ctx.inject_nan_at.end()) {
    loss = loss * std::numeric_limits<double>::quiet_NaN();
    ctx.inject_nan_at.erase(poison);
  }
  if (!AllFinite(loss)) return false;
  loss.backward();
  for (const auto& g : problem.groups)
    if (Active(g, phase))
      for (const auto& t : g.tensors)
        if (!AllFinite(t.grad())) return false;
  good.Save(problem, adams);
  const double factor = LrFactor(s, i);
  for (size_t k = 0; k < adams.size(); ++k) {
    if (!Active(problem.groups[k], phase)) continue;
    const bool noise = problem.groups[k].name == kNoiseGroup;
    adams[k].Step(s.grad_clip, noise ? factor * s.noise_lr_scale : factor);
  }
  return true;
}

}  // namespace

const char* PhaseName(Phase phase) {
  switch (phase) {
    case Phase::kWPlus:
      return "wplus";
    case Phase::kNoise:
      return "noise";
    case Phase::kJoint:
      return "joint";
    case Phase::kPixels:
      return "pixels";
  }
  return "?";
}

Phase PhaseAt(PhaseSchedule schedule, int phase_steps, int i, int total) {
  switch (schedule) {
    case PhaseSchedule::kJoint:
      return Phase::kJoint;
    case PhaseSchedule::kSequential:
      return i < total / 2 ? Phase::kWPlus : Phase::kNoise;
    case PhaseSchedule::kAlternate:
      return (i % (2 * phase_steps)) < phase_steps ? Phase::kWPlus
                                                   : Phase::kNoise;
  }
  return Phase::kJoint;
}

double LrFactor(const FitSettings& s, int i) {
  double f = 1;
  if (i < s.warmup_steps) f = double(i + 1) / s.warmup_steps;
  if (s.lr_decay == LrDecay::kCosine && s.iterations > 1) {
    const double t = std::min(1.0, double(i) / (s.iterations - 1));
    f *= s.lr_final + (1 - s.lr_final) * 0.5 * (1 + std::cos(M_PI * t));
  }
  return f;
}

double FitContext::Elapsed() const {
  return std::chrono::duration<double>(Clock::now() - job_start).count();
}

FitOutcome EvaluateNow(FitProblem& problem, Phase phase) {
  torch::NoGradGuard no_grad;
  LossTerms terms = problem.evaluate(phase);
  auto vec = [](const torch::Tensor& t) {
    auto c = t.detach().to(torch::kFloat64).cpu().contiguous();
    return std::vector<double>(c.data_ptr<double>(),
                               c.data_ptr<double>() + c.numel());
  };
  FitOutcome out;
  out.mse = vec(terms.mse);
  out.vgg = vec(terms.vgg);
  out.total = vec(terms.total);
  return out;
}

StatusOr<FitOutcome> RunFit(FitProblem& problem, const FitSettings& settings,
                            FitContext& ctx) {
  std::vector<AdamGroup> adams;
  for (const auto& g : problem.groups)
    adams.emplace_back(g.tensors, settings.lr, settings.optimizer,
                       settings.adam_beta1);
  const int64_t batch = problem.groups[0].tensors[0].size(0);
  const auto start_names = SplitStarts(settings.start, batch);

  int i = LoadFitCheckpoint(settings.checkpoint_path, problem, adams);
  Clock::time_point saved = Clock::now();
  GoodState good;
  good.Save(problem, adams);
  PhaseStallTest stall(settings.window, settings.rel_tolerance);
  int retries = 0;
  Phase phase = problem.single_phase;

  for (; i < settings.iterations; ++i) {
    if (ctx.cancel && ctx.cancel->cancelled())
      return CancelledError("cancelled at " + settings.stage + " iteration " +
                            std::to_string(i));
    if (settings.deadline_s > 0 && ctx.Elapsed() > settings.deadline_s) break;
    phase = problem.alternates
                ? PhaseAt(settings.schedule, settings.phase_steps, i,
                          settings.iterations)
                : problem.single_phase;
    const auto t0 = Clock::now();
    LossTerms terms;
    if (!GuardedStep(problem, phase, i, settings, adams, good, ctx, terms)) {
      // Roll back to the state before the step that led here, halve lr.
      ++ctx.nonfinite_events;
      if (++retries > settings.max_nonfinite_retries) {
        return AbortedError("non-finite loss or gradient in " + settings.stage +
                            " (start " + settings.start + ") at iteration " +
                            std::to_string(i) + " persisted after " +
                            std::to_string(settings.max_nonfinite_retries) +
                            " retries with halved step sizes");
      }
      RestoreVariables(problem, good.variables);
      for (size_t k = 0; k < adams.size(); ++k) {
        adams[k].SetState(good.adams[k]);
        adams[k].set_lr(adams[k].lr() * 0.5);
      }
      ReportWarning(settings, i + 1,
                    "non-finite step: restored last good state, lr halved",
                    ctx);
      --i;
      continue;
    }
    retries = 0;
    StepRecord step;
    step.phase = phase;
    step.iteration = i + 1;
    step.terms = terms;
    step.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    const double total = RecordStep(problem, settings, start_names, step, ctx);
    if (!settings.checkpoint_path.empty() && settings.checkpoint_every > 0 &&
        ((i + 1) % settings.checkpoint_every == 0 ||
         std::chrono::duration<double>(Clock::now() - saved).count() >=
             kMaxSecondsBetweenCheckpoints)) {
      MG_RETURN_IF_ERROR(
          SaveFitCheckpoint(settings.checkpoint_path, i + 1, problem, adams));
      saved = Clock::now();
    }
    if (settings.adaptive) {
      stall.Add(phase, total);
      if (i + 1 >= settings.min_iterations && stall.AllStalled()) {
        ++i;
        break;
      }
    }
  }
  FitOutcome out = EvaluateNow(problem, phase);
  bool final_ok = true;
  for (double t : out.total) final_ok = final_ok && std::isfinite(t);
  if (!final_ok) {  // the last step went bad: keep the last good variables
    ++ctx.nonfinite_events;
    RestoreVariables(problem, good.variables);
    out = EvaluateNow(problem, phase);
  }
  out.iterations = i;
  return out;
}

}  // namespace mg
