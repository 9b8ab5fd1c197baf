#include "server/jobs/job_progress.h"

#include <algorithm>

#include "server/jobs/job_options.h"

namespace mg::server {

namespace {
// Engine kinds onto the API's: warnings stay warnings; steps, stage starts
// and the engine's "done" are progress (the job's SUMMARY event comes from
// the scheduler once the results are written).
pb::EventKind KindFor(ProgressKind kind) {
  return kind == ProgressKind::kWarning ? pb::WARNING : pb::PROGRESS;
}
}  // namespace

pb::JobProgress LiveProgress::progress() const {
  std::lock_guard<std::mutex> lock(mu_);
  return progress_;
}

void LiveProgress::set_progress(pb::JobProgress p) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    progress_ = std::move(p);
  }
  updated_ns_.store(SteadyNowNs());
}

double LiveProgress::seconds_quiet() const {
  return (SteadyNowNs() - updated_ns_.load()) * 1e-9;
}

JobProgress::JobProgress(std::string job_id, const pb::JobOptions& options,
                         EventHub* hub, ServiceMetrics* metrics,
                         EtaEstimator* eta, LiveProgress* live, Now now)
    : job_id_(std::move(job_id)),
      options_(options),
      method_(NormalizeJobOptions(options).method()),
      hub_(hub),
      metrics_(metrics),
      eta_(eta),
      live_(live),
      now_(std::move(now)),
      stage_entered_(now_()) {
  timeline_.emplace_back();  // the time before the first event
}

double JobProgress::Seconds(Clock::time_point from, Clock::time_point to) {
  return std::chrono::duration<double>(to - from).count();
}

void JobProgress::CloseStage(const std::string& next, Clock::time_point now) {
  timeline_.back().seconds = Seconds(stage_entered_, now);
  stage_entered_ = now;
  const std::string& name = timeline_.back().stage;
  if (name == next) return;
  if (!name.empty()) {
    double seconds = 0;
    for (size_t i = named_from_; i < timeline_.size(); ++i)
      seconds += timeline_[i].seconds;
    metrics_->stage_duration(name).Observe(seconds);
  }
  named_from_ = timeline_.size();  // where the next name begins
}

void JobProgress::TrackStage(const ProgressEvent& e, Clock::time_point now) {
  StageTiming& current = timeline_.back();
  // A note or warning inside a stage does not start another one; a step of
  // another start or resolution does.
  const bool same = e.stage == current.stage &&
                    (e.iteration == 0 || (e.start == current.start &&
                                          e.resolution == current.resolution));
  if (same) {
    current.steps = std::max(current.steps, e.iteration);
    return;
  }
  CloseStage(e.stage, now);
  timeline_.push_back({e.stage, e.start, e.resolution, e.iteration, 0});
}

void JobProgress::OnProgress(const ProgressEvent& e) {
  const Clock::time_point now = now_();
  TrackStage(e, now);
  if (e.kind == ProgressKind::kStep) {
    metrics_->optimizer_iterations().Increment();
    if (e.step_seconds > 0) {
      metrics_->optimizer_step().Observe(e.step_seconds);
      eta_->ObserveStep(method_, e.resolution, e.step_seconds);
    }
    for (const char* term : {"mse", "vgg", "total"}) {
      auto it = e.losses.find(term);
      if (it != e.losses.end()) metrics_->SetJobLoss(job_id_, term, it->second);
    }
  }

  // A run of a configuration seen before is timed by its profile; else the
  // engine's own estimate (from this run's steps) stands.
  RunPosition at;
  at.index = timeline_.size() - 1;
  at.stage = timeline_.back();
  at.stage.seconds = Seconds(stage_entered_, now);
  at.iteration = e.iteration;
  at.budget = e.budget;
  for (size_t i = 0; i + 1 < timeline_.size(); ++i)
    at.before += timeline_[i].seconds;
  const std::optional<double> learned = eta_->EstimateRemaining(options_, at);
  double eta = learned ? *learned : e.eta_seconds;
  if (eta > 0 || learned) {
    live_->set_eta_seconds(eta);
  } else if (live_->eta_seconds() >= 0) {
    // A server-side stage (decode, write) of a configuration never run
    // carries no estimate of its own: the latest one stands, not 0.
    eta = live_->eta_seconds();
  }

  pb::JobProgress where;
  where.set_stage(e.stage);
  where.set_iteration(e.iteration);
  where.set_budget(e.budget);
  where.set_resolution(e.resolution);
  where.set_start(e.start);
  live_->set_progress(std::move(where));

  pb::JobEvent ev;
  ev.set_kind(KindFor(e.kind));
  ev.set_state(pb::RUNNING);
  ev.set_stage(e.stage);
  ev.set_start(e.start);
  ev.set_phase(e.phase);
  ev.set_resolution(e.resolution);
  ev.set_iteration(e.iteration);
  ev.set_budget(e.budget);
  for (const auto& [k, v] : e.losses) (*ev.mutable_losses())[k] = v;
  ev.set_step_seconds(e.step_seconds);
  ev.set_eta_seconds(eta);
  ev.set_message(e.message);
  hub_->Publish(job_id_, std::move(ev));
}

void JobProgress::Finish(bool completed) {
  CloseStage("", now_());
  metrics_->ClearJobLoss(job_id_);
  if (completed) eta_->ObserveRun(options_, timeline_);
}

}  // namespace mg::server
