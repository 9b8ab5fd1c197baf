#include "core/engine/optim/fit_loop.h"

#include <torch/torch.h>

#include <algorithm>
#include <filesystem>
#include <limits>
#include <sstream>

namespace mg {

namespace {

using Clock = std::chrono::steady_clock;

std::vector<std::string> SplitStarts(const std::string& starts, int64_t n) {
  std::vector<std::string> out;
  std::stringstream ss(starts);
  std::string item;
  while (std::getline(ss, item, '+')) out.push_back(item);
  while (static_cast<int64_t>(out.size()) < n) out.push_back(starts);
  return out;
}

bool Active(const VariableGroup& g, Phase phase) {
  if (phase == Phase::kJoint) return true;
  return std::find(g.phases.begin(), g.phases.end(), phase) != g.phases.end();
}

std::vector<torch::Tensor> Snapshot(const FitProblem& p) {
  std::vector<torch::Tensor> s;
  for (const auto& g : p.groups)
    for (const auto& t : g.tensors) s.push_back(t.detach().clone());
  return s;
}

void Restore(FitProblem& p, const std::vector<torch::Tensor>& s) {
  torch::NoGradGuard no_grad;
  size_t k = 0;
  for (auto& g : p.groups)
    for (auto& t : g.tensors) t.copy_(s[k++]);
}

bool AllFinite(const torch::Tensor& t) {
  return t.defined() ? torch::isfinite(t).all().item<bool>() : true;
}

// Checkpoint: [iteration, lr] then every variable, then each group's Adam.
Status SaveCheckpoint(const std::string& path, int iteration,
                      const FitProblem& p,
                      const std::vector<AdamGroup>& adams) {
  std::vector<torch::Tensor> all = {torch::tensor(
      {static_cast<double>(iteration), adams[0].lr()}, torch::kFloat64)};
  for (auto& t : Snapshot(p)) all.push_back(t);
  for (const auto& a : adams)
    for (auto& t : a.State()) all.push_back(t);
  const std::string tmp = path + ".tmp";
  try {
    torch::save(all, tmp);
  } catch (const c10::Error& e) {
    return InternalError("cannot write checkpoint " + tmp);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);  // atomic: never a torn file
  if (ec) return InternalError("cannot move checkpoint to " + path);
  return OkStatus();
}

// Returns the iteration to resume from (0 when there is nothing usable).
int LoadCheckpoint(const std::string& path, FitProblem& p,
                   std::vector<AdamGroup>& adams) {
  if (path.empty() || !std::filesystem::exists(path)) return 0;
  std::vector<torch::Tensor> all;
  try {
    torch::load(all, path);
  } catch (const c10::Error&) {
    return 0;  // unreadable: start over rather than fail the job
  }
  size_t n_vars = 0, n_adam = 0;
  for (const auto& g : p.groups) n_vars += g.tensors.size();
  for (const auto& a : adams) n_adam += 2 * a.params().size() + 1;
  if (all.size() != 1 + n_vars + n_adam) return 0;
  std::vector<torch::Tensor> vars(all.begin() + 1, all.begin() + 1 + n_vars);
  size_t k = 0;
  for (const auto& g : p.groups)
    for (const auto& t : g.tensors)
      if (!vars[k++].sizes().equals(t.sizes())) return 0;
  Restore(p, vars);
  size_t off = 1 + n_vars;
  for (auto& a : adams) {
    const size_t len = 2 * a.params().size() + 1;
    a.SetState({all.begin() + off, all.begin() + off + len});
    a.set_lr(all[0][1].item<double>());
    off += len;
  }
  return static_cast<int>(all[0][0].item<double>());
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
    adams.emplace_back(g.tensors, settings.lr, settings.optimizer);
  const int64_t batch = problem.groups[0].tensors[0].size(0);
  const auto start_names = SplitStarts(settings.start, batch);

  int i = LoadCheckpoint(settings.checkpoint_path, problem, adams);
  std::vector<double> totals;  // summed over the batch, per iteration
  auto last_good = Snapshot(problem);
  auto last_good_adam = std::vector<std::vector<torch::Tensor>>();
  for (const auto& a : adams) last_good_adam.push_back(a.State());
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
    for (auto& g : problem.groups)
      for (auto& t : g.tensors)
        if (t.grad().defined()) t.mutable_grad().zero_();

    LossTerms terms = problem.evaluate(phase);
    torch::Tensor loss = terms.total.sum();
    if (std::find(ctx.inject_nan_at.begin(), ctx.inject_nan_at.end(),
                  ctx.done_steps) != ctx.inject_nan_at.end()) {
      loss = loss * std::numeric_limits<double>::quiet_NaN();
      ctx.inject_nan_at.erase(std::find(
          ctx.inject_nan_at.begin(), ctx.inject_nan_at.end(), ctx.done_steps));
    }
    bool finite = AllFinite(loss);
    if (finite) {
      loss.backward();
      for (const auto& g : problem.groups)
        if (Active(g, phase))
          for (const auto& t : g.tensors)
            finite = finite && AllFinite(t.grad());
    }
    if (!finite) {
      // Roll back to the state before the step that led here, halve lr.
      ++ctx.nonfinite_events;
      if (++retries > settings.max_nonfinite_retries) {
        return AbortedError("non-finite loss or gradient in " + settings.stage +
                            " (start " + settings.start + ") at iteration " +
                            std::to_string(i) + " persisted after " +
                            std::to_string(settings.max_nonfinite_retries) +
                            " retries with halved step sizes");
      }
      Restore(problem, last_good);
      for (size_t k = 0; k < adams.size(); ++k) {
        adams[k].SetState(last_good_adam[k]);
        adams[k].set_lr(adams[k].lr() * 0.5);
      }
      if (ctx.progress) {
        ProgressEvent ev;
        ev.stage = settings.stage;
        ev.start = settings.start;
        ev.iteration = i + 1;
        ev.budget = settings.iterations;
        ev.message = "non-finite step: restored last good state, lr halved";
        ctx.progress->OnProgress(ev);
      }
      --i;
      continue;
    }
    retries = 0;
    last_good = Snapshot(problem);
    for (size_t k = 0; k < adams.size(); ++k)
      last_good_adam[k] = adams[k].State();
    for (size_t k = 0; k < adams.size(); ++k)
      if (Active(problem.groups[k], phase)) adams[k].Step(settings.grad_clip);

    const double step_s =
        std::chrono::duration<double>(Clock::now() - t0).count();
    ++ctx.done_steps;
    ctx.step_seconds_sum += step_s;
    const double scale =
        ctx.working_resolution > 0 && settings.resolution > 0
            ? double(settings.resolution) / ctx.working_resolution
            : 1.0;
    ctx.done_work += batch * scale * scale;
    auto mse = terms.mse.detach().to(torch::kFloat64).cpu();
    auto vgg = terms.vgg.detach().to(torch::kFloat64).cpu();
    auto tot = terms.total.detach().to(torch::kFloat64).cpu();
    totals.push_back(tot.sum().item<double>());
    if (ctx.history) {
      for (int64_t b = 0; b < batch; ++b) {
        ctx.history->push_back({settings.stage, start_names[b],
                                PhaseName(phase), settings.resolution, i + 1,
                                mse[b].item<double>(), vgg[b].item<double>(),
                                tot[b].item<double>(), ctx.Elapsed()});
      }
    }
    if (ctx.progress) {
      ProgressEvent ev;
      ev.stage = settings.stage;
      ev.start = settings.start;
      ev.phase = PhaseName(phase);
      ev.resolution = settings.resolution;
      ev.iteration = i + 1;
      ev.budget = settings.iterations;
      const int64_t best = tot.argmin().item<int64_t>();
      ev.losses = {{"mse", mse[best].item<double>()},
                   {"vgg", vgg[best].item<double>()},
                   {"total", tot[best].item<double>()}};
      if (batch > 1)
        for (int64_t b = 0; b < batch; ++b)
          ev.losses["total_" + start_names[b]] = tot[b].item<double>();
      ev.step_seconds = step_s;
      ev.eta_seconds = std::max(0.0, ctx.planned_work - ctx.done_work) *
                       ctx.step_seconds_sum / ctx.done_work;
      ctx.progress->OnProgress(ev);
    }
    if (ctx.snapshot && ctx.snapshot_every > 0 && problem.maps &&
        ctx.done_steps % ctx.snapshot_every == 0) {
      torch::NoGradGuard no_grad;
      const int64_t best = tot.argmin().item<int64_t>();
      ctx.snapshot(problem.maps().narrow(0, best, 1), ctx.done_steps,
                   settings.stage);
    }
    if (!settings.checkpoint_path.empty() && settings.checkpoint_every > 0 &&
        (i + 1) % settings.checkpoint_every == 0) {
      MG_RETURN_IF_ERROR(
          SaveCheckpoint(settings.checkpoint_path, i + 1, problem, adams));
    }
    const int n = static_cast<int>(totals.size());
    if (settings.adaptive && i + 1 >= settings.min_iterations &&
        n > settings.window) {
      const double before = totals[n - 1 - settings.window];
      const double best_recent =
          *std::min_element(totals.end() - settings.window, totals.end());
      if (before - best_recent < settings.rel_tolerance * std::abs(before)) {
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
    Restore(problem, last_good);
    out = EvaluateNow(problem, phase);
  }
  out.iterations = i;
  return out;
}

}  // namespace mg
