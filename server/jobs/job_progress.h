// Bridges the engine's ProgressSink to the event hub and the metrics: one
// PROGRESS event per step, stage timings, live loss gauges, learned ETAs.
#pragma once

#include <atomic>
#include <chrono>
#include <string>

#include "core/engine/progress.h"
#include "server/events/event_hub.h"
#include "server/jobs/eta.h"
#include "server/metrics/service_metrics.h"

namespace mg::server {

class JobProgress : public ProgressSink {
 public:
  JobProgress(std::string job_id, pb::Method method, EventHub* hub,
              ServiceMetrics* metrics, EtaEstimator* eta,
              std::atomic<double>* latest_eta)
      : job_id_(std::move(job_id)),
        method_(method),
        hub_(hub),
        metrics_(metrics),
        eta_(eta),
        latest_eta_(latest_eta) {}

  void OnProgress(const ProgressEvent& event) override;
  // Closes the current stage's timing and clears the loss gauges.
  void Finish();

 private:
  using Clock = std::chrono::steady_clock;
  std::string job_id_;
  pb::Method method_;
  EventHub* hub_;
  ServiceMetrics* metrics_;
  EtaEstimator* eta_;
  std::string stage_;
  Clock::time_point stage_start_;
  std::atomic<double>* latest_eta_;  // read by GetJob
};

}  // namespace mg::server
