// Bridges the engine's ProgressSink to the event hub and the metrics: one
// PROGRESS event per step, stage timings, live loss gauges, learned ETAs
// (eta.h) and the live progress that GetJob shows.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <optional>
#include <string>

#include "core/engine/progress.h"
#include "server/events/event_hub.h"
#include "server/jobs/eta.h"
#include "server/metrics/service_metrics.h"
#include "server/util/clock.h"

namespace mg::server {

// What GetJob and ListJobs show of a running job; JobProgress writes it.
class LiveProgress {
 public:
  double eta_seconds() const { return eta_seconds_.load(); }
  void set_eta_seconds(double s) { eta_seconds_.store(s); }
  pb::JobProgress progress() const;
  void set_progress(pb::JobProgress p);
  // Seconds since the latest set_progress, or since this object was made
  // (the claim) before the first.
  double seconds_quiet() const;

 private:
  std::atomic<double> eta_seconds_{-1};  // latest whole-job estimate
  std::atomic<int64_t> updated_ns_{SteadyNowNs()};
  mutable std::mutex mu_;
  pb::JobProgress progress_;  // guarded by mu_
};

class JobProgress : public ProgressSink {
 public:
  using Clock = std::chrono::steady_clock;
  // Stage timings read `now` (a test's own clock; the steady clock else).
  using Now = std::function<Clock::time_point()>;
  JobProgress(std::string job_id, const pb::JobOptions& options, EventHub* hub,
              ServiceMetrics* metrics, EtaEstimator* eta, LiveProgress* live,
              Now now = Clock::now);

  void OnProgress(const ProgressEvent& event) override;
  // Closes the current stage's timing and clears the loss gauges; a
  // `completed` run teaches the ETA its stage profile.
  void Finish(bool completed);
  // The stage of the latest event ("register", "optimise", ...; empty
  // before the first).
  const std::string& stage() const { return timeline_.back().stage; }

 private:
  // Ends the current stage in the timeline when `e` starts another one.
  void TrackStage(const ProgressEvent& e, Clock::time_point now);
  // Closes the current stage at `now`; when the next one has another name
  // (`next`), the stage-duration metric gets the time under this name.
  void CloseStage(const std::string& next, Clock::time_point now);
  static double Seconds(Clock::time_point from, Clock::time_point to);

  std::string job_id_;
  pb::JobOptions options_;
  pb::Method method_;
  EventHub* hub_;
  ServiceMetrics* metrics_;
  EtaEstimator* eta_;
  LiveProgress* live_;
  Now now_;
  // The run's stages so far; the last is the current one, entered at
  // `stage_entered_`. The first, unnamed, covers the time before the first
  // event. The metric times a name across its consecutive stages (refine
  // at every resolution is one "refine"), from timeline_[named_from_].
  RunProfile timeline_;
  Clock::time_point stage_entered_;
  size_t named_from_ = 0;
};

}  // namespace mg::server
