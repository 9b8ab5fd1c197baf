// Every metric mgserver exposes, on a prometheus-cpp Registry, registered at
// start-up so each name is present in /metrics from the first scrape
// (labelled ones at zero), plus the process_* metrics of
// server/metrics/process_collector.h.
#pragma once

#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <chrono>
#include <mutex>
#include <string>
#include <vector>

#include "server/metrics/grpc_server_metrics.h"
#include "server/metrics/process_collector.h"

namespace mg::server {

class ServiceMetrics {
 public:
  // model_hash: ServerInfo.model_hash, or "none" without a model.
  explicit ServiceMetrics(const std::string& version,
                          const std::string& model_hash = "none");

  // The text exposition format 0.0.4 of everything, for GET /metrics.
  std::string Exposition() const;

  // state: queued|running|succeeded|failed|cancelled.
  prometheus::Gauge& jobs(const std::string& state) {
    return jobs_.Add({{"state", state}});
  }
  prometheus::Counter& jobs_finished(const std::string& outcome) {
    return jobs_finished_.Add({{"outcome", outcome}});
  }
  prometheus::Gauge& queue_depth() { return queue_depth_; }
  // 1 on the replica that exports the cluster's job gauges (a single
  // server always); 0 on the other replicas, whose mg_jobs read 0.
  prometheus::Gauge& metrics_leader() { return metrics_leader_; }
  prometheus::Gauge& workers() { return workers_; }
  // A worker took a job / finished one: mg_workers_busy and the busy time.
  void WorkerStarted();
  void WorkerFinished();
  prometheus::Histogram& job_duration() { return job_duration_; }
  prometheus::Histogram& stage_duration(const std::string& stage);
  // method: the job's method (materialgan|perpixel).
  prometheus::Histogram& queue_wait(const std::string& method);
  prometheus::Histogram& job_run(const std::string& method);
  prometheus::Counter& optimizer_iterations() { return optimizer_iterations_; }
  prometheus::Histogram& optimizer_step() { return optimizer_step_; }
  prometheus::Counter& nonfinite_events() { return nonfinite_events_; }
  // One finished MaterialGan RPC: mg_grpc_requests_total.
  void ObserveRpc(const std::string& method, const std::string& code);
  GrpcServerMetrics& grpc_server() { return grpc_server_; }
  prometheus::Counter& upload_bytes() { return upload_bytes_; }
  // Calls refused UNAUTHENTICATED (their log lines are rate-limited).
  prometheus::Counter& auth_failures() { return auth_failures_; }
  prometheus::Gauge& uploads_in_flight() { return uploads_in_flight_; }
  prometheus::Gauge& staging_bytes() { return staging_bytes_; }
  void SetJobLoss(const std::string& job_id, const std::string& term,
                  double value);
  void ClearJobLoss(const std::string& job_id);

 private:
  using Clock = std::chrono::steady_clock;
  void AccrueBusyTimeLocked(Clock::time_point now) const;

  prometheus::Registry registry_;
  ProcessCollector process_;
  GrpcServerMetrics grpc_server_;
  // Families whose series come and go (mg_job_loss): their HELP and TYPE
  // are written even while they have none.
  std::vector<std::pair<std::string, std::string>> sparse_families_;
  prometheus::Family<prometheus::Gauge>& jobs_;
  prometheus::Family<prometheus::Counter>& jobs_finished_;
  prometheus::Gauge& queue_depth_;
  prometheus::Gauge& metrics_leader_;
  prometheus::Gauge& workers_;
  prometheus::Gauge& workers_busy_;
  prometheus::Counter& worker_busy_seconds_;
  prometheus::Histogram& job_duration_;
  prometheus::Family<prometheus::Histogram>& stage_duration_;
  prometheus::Family<prometheus::Histogram>& queue_wait_;
  prometheus::Family<prometheus::Histogram>& job_run_;
  prometheus::Counter& optimizer_iterations_;
  prometheus::Histogram& optimizer_step_;
  prometheus::Counter& nonfinite_events_;
  prometheus::Family<prometheus::Counter>& grpc_requests_;
  prometheus::Counter& upload_bytes_;
  prometheus::Counter& auth_failures_;
  prometheus::Gauge& uploads_in_flight_;
  prometheus::Gauge& staging_bytes_;
  prometheus::Family<prometheus::Gauge>& job_loss_;

  mutable std::mutex busy_mu_;
  mutable Clock::time_point busy_since_ = Clock::now();
  int busy_ = 0;
};

}  // namespace mg::server
