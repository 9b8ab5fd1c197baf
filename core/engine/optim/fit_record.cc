#include "core/engine/optim/fit_record.h"

#include <torch/torch.h>

namespace mg {

double RecordStep(FitProblem& problem, const FitSettings& settings,
                  const std::vector<std::string>& start_names,
                  const StepRecord& step, FitContext& ctx) {
  const int64_t batch = static_cast<int64_t>(start_names.size());
  ++ctx.done_steps;
  const double scale =
      ctx.working_resolution > 0 && settings.resolution > 0
          ? double(settings.resolution) / ctx.working_resolution
          : 1.0;
  ctx.work.Record(problem.work, batch * scale * scale, step.seconds);
  const std::vector<double>& m = step.mse;
  const std::vector<double>& v = step.vgg;
  const std::vector<double>& t = step.total;
  int64_t best = 0;
  double sum = 0;
  for (int64_t b = 0; b < batch; ++b) {
    sum += t[b];
    if (t[b] < t[best]) best = b;
  }
  const char* phase = PhaseName(step.phase);
  if (ctx.history) {
    const double elapsed = ctx.Elapsed();
    for (int64_t b = 0; b < batch; ++b)
      ctx.history->push_back({settings.stage, start_names[b], phase,
                              settings.resolution, step.iteration, m[b], v[b],
                              t[b], elapsed});
  }
  if (ctx.progress) {
    ProgressEvent ev;
    ev.kind = ProgressKind::kStep;
    ev.stage = settings.stage;
    ev.start = settings.start;
    ev.phase = phase;
    ev.resolution = settings.resolution;
    ev.iteration = step.iteration;
    ev.budget = settings.iterations;
    ev.losses = {{"mse", m[best]}, {"vgg", v[best]}, {"total", t[best]}};
    if (!step.validation.empty())
      ev.losses["validation"] = step.validation[best];
    if (batch > 1)
      for (int64_t b = 0; b < batch; ++b)
        ev.losses["total_" + start_names[b]] = t[b];
    ev.step_seconds = step.seconds;
    ev.eta_seconds = ctx.work.RemainingSeconds();
    ctx.progress->OnProgress(ev);
  }
  if (ctx.snapshot && ctx.snapshot_every > 0 && problem.maps &&
      ctx.done_steps % ctx.snapshot_every == 0) {
    torch::NoGradGuard no_grad;
    ctx.snapshot(problem.maps().narrow(0, best, 1).to(torch::kCPU),
                 ctx.done_steps, settings.stage);
  }
  return sum;
}

void ReportWarning(const FitSettings& settings, int iteration,
                   const std::string& message, FitContext& ctx) {
  if (!ctx.progress) return;
  ProgressEvent ev;
  ev.kind = ProgressKind::kWarning;
  ev.stage = settings.stage;
  ev.start = settings.start;
  ev.iteration = iteration;
  ev.budget = settings.iterations;
  ev.message = message;
  ctx.progress->OnProgress(ev);
}

}  // namespace mg
