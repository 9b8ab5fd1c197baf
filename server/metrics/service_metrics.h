// Every metric mgserver exposes, registered at start-up so each name is
// present in /metrics from the first scrape (labelled ones at zero).
#pragma once

#include <string>

#include "server/metrics/prometheus.h"

namespace mg::server {

class ServiceMetrics {
 public:
  explicit ServiceMetrics(const std::string& version);

  prom::Registry& registry() { return registry_; }

  // state: queued|running|succeeded|failed|cancelled.
  prom::Gauge& jobs(const std::string& state) {
    return jobs_.Add({{"state", state}});
  }
  prom::Counter& jobs_finished(const std::string& outcome) {
    return jobs_finished_.Add({{"outcome", outcome}});
  }
  prom::Gauge& queue_depth() { return queue_depth_; }
  prom::Gauge& workers() { return workers_; }
  prom::Gauge& workers_busy() { return workers_busy_; }
  prom::Histogram& job_duration() { return job_duration_; }
  prom::Histogram& stage_duration(const std::string& stage);
  prom::Counter& optimizer_iterations() { return optimizer_iterations_; }
  prom::Histogram& optimizer_step() { return optimizer_step_; }
  prom::Counter& nonfinite_events() { return nonfinite_events_; }
  prom::Counter& grpc_requests(const std::string& method,
                               const std::string& code) {
    return grpc_requests_.Add({{"method", method}, {"code", code}});
  }
  prom::Counter& upload_bytes() { return upload_bytes_; }
  void SetJobLoss(const std::string& job_id, const std::string& term,
                  double value);
  void ClearJobLoss(const std::string& job_id);

 private:
  prom::Registry registry_;
  prom::Family<prom::Gauge>& jobs_;
  prom::Family<prom::Counter>& jobs_finished_;
  prom::Gauge& queue_depth_;
  prom::Gauge& workers_;
  prom::Gauge& workers_busy_;
  prom::Histogram& job_duration_;
  prom::Family<prom::Histogram>& stage_duration_;
  prom::Counter& optimizer_iterations_;
  prom::Histogram& optimizer_step_;
  prom::Counter& nonfinite_events_;
  prom::Family<prom::Counter>& grpc_requests_;
  prom::Counter& upload_bytes_;
  prom::Family<prom::Gauge>& job_loss_;
};

}  // namespace mg::server
