#include "server/jobs/job_progress.h"

#include <algorithm>
#include <cctype>

namespace mg::server {

namespace {
// The engine's messages are notes ("fitting 7 views at 64x64"), warnings
// (they say so or report a non-finite recovery) and, on the final "done"
// event, the summary JSON, whose "nonfinite_events" key is no warning.
bool IsWarning(const std::string& stage, std::string message) {
  if (stage == "done") return false;
  std::transform(message.begin(), message.end(), message.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return message.rfind("warning", 0) == 0 ||
         message.find("non-finite") != std::string::npos ||
         message.find("nonfinite") != std::string::npos;
}
}  // namespace

void JobProgress::OnProgress(const ProgressEvent& e) {
  if (e.stage != stage_) {
    Clock::time_point now = Clock::now();
    if (!stage_.empty()) {
      metrics_->stage_duration(stage_).Observe(
          std::chrono::duration<double>(now - stage_start_).count());
    }
    stage_ = e.stage;
    stage_start_ = now;
  }
  if (e.iteration > 0) {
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
  if (e.eta_seconds > 0) latest_eta_->store(e.eta_seconds);

  pb::JobEvent ev;
  ev.set_kind(IsWarning(e.stage, e.message) ? pb::WARNING : pb::PROGRESS);
  ev.set_state(pb::RUNNING);
  ev.set_stage(e.stage);
  ev.set_start(e.start);
  ev.set_phase(e.phase);
  ev.set_resolution(e.resolution);
  ev.set_iteration(e.iteration);
  ev.set_budget(e.budget);
  for (const auto& [k, v] : e.losses) (*ev.mutable_losses())[k] = v;
  ev.set_step_seconds(e.step_seconds);
  ev.set_eta_seconds(e.eta_seconds);
  ev.set_message(e.message);
  hub_->Publish(job_id_, std::move(ev));
}

void JobProgress::Finish() {
  if (!stage_.empty()) {
    metrics_->stage_duration(stage_).Observe(
        std::chrono::duration<double>(Clock::now() - stage_start_).count());
    stage_.clear();
  }
  metrics_->ClearJobLoss(job_id_);
}

}  // namespace mg::server
