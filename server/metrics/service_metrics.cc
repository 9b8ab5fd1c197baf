#include "server/metrics/service_metrics.h"

#include <prometheus/text_serializer.h>

#include <algorithm>

#include "materialgan/v1/materialgan.pb.h"

namespace mg::server {

namespace {

using prometheus::Histogram;

// Jobs last from seconds (tiny per-pixel runs) to hours (MaterialGAN on CPU).
const Histogram::BucketBoundaries kJobBuckets = {
    1, 5, 15, 30, 60, 120, 300, 600, 1200, 1800, 3600, 7200};
// Queue waits: none (an idle worker) to hours (a long queue).
const Histogram::BucketBoundaries kWaitBuckets = {
    0.1, 0.5, 1, 5, 15, 30, 60, 120, 300, 600, 1800, 3600, 7200};
// One optimiser step: milliseconds (per-pixel) to seconds (GAN on CPU).
const Histogram::BucketBoundaries kStepBuckets = {
    0.001, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10};

const char* const kStates[] = {"queued", "running", "succeeded", "failed",
                               "cancelled"};
const char* const kOutcomes[] = {"succeeded", "failed", "cancelled"};
const char* const kStages[] = {"decode", "register", "optimise",
                               "trial",  "refine",   "write"};
const char* const kJobMethods[] = {"materialgan", "perpixel"};
const char* const kRpcs[] = {"SubmitJob", "WatchJob",         "GetJob",
                             "ListJobs",  "CancelJob",        "DownloadResults",
                             "DeleteJob", "DeleteTenantData", "GetServerInfo"};
constexpr char kJobLoss[] = "mg_job_loss";
constexpr char kJobLossHelp[] = "Latest loss terms of running jobs.";

}  // namespace

ServiceMetrics::ServiceMetrics(const std::string& version,
                               const std::string& model_hash)
    : grpc_server_(registry_),
      sparse_families_{{kJobLoss, kJobLossHelp}},
      jobs_(prometheus::BuildGauge()
                .Name("mg_jobs")
                .Help("Jobs in the store by state.")
                .Register(registry_)),
      jobs_finished_(
          prometheus::BuildCounter()
              .Name("mg_jobs_finished_total")
              .Help("Jobs that reached a terminal state, by outcome.")
              .Register(registry_)),
      queue_depth_(prometheus::BuildGauge()
                       .Name("mg_queue_depth")
                       .Help("Jobs waiting for a worker.")
                       .Register(registry_)
                       .Add({})),
      metrics_leader_(prometheus::BuildGauge()
                          .Name("mg_metrics_leader")
                          .Help("1 on the replica that exports the cluster's "
                                "job gauges, 0 on the others.")
                          .Register(registry_)
                          .Add({})),
      workers_(prometheus::BuildGauge()
                   .Name("mg_workers")
                   .Help("Worker threads in the pool.")
                   .Register(registry_)
                   .Add({})),
      workers_busy_(prometheus::BuildGauge()
                        .Name("mg_workers_busy")
                        .Help("Workers running a job.")
                        .Register(registry_)
                        .Add({})),
      worker_busy_seconds_(
          prometheus::BuildCounter()
              .Name("mg_worker_busy_seconds_total")
              .Help("Worker time spent running jobs; its rate over mg_workers "
                    "is the utilisation.")
              .Register(registry_)
              .Add({})),
      job_duration_(prometheus::BuildHistogram()
                        .Name("mg_job_duration_seconds")
                        .Help("Wall time of finished job runs.")
                        .Register(registry_)
                        .Add({}, kJobBuckets)),
      stage_duration_(prometheus::BuildHistogram()
                          .Name("mg_stage_duration_seconds")
                          .Help("Wall time of pipeline stages.")
                          .Register(registry_)),
      queue_wait_(prometheus::BuildHistogram()
                      .Name("mg_queue_wait_seconds")
                      .Help("Time from submission to a worker starting the "
                            "job, by job method.")
                      .Register(registry_)),
      job_run_(prometheus::BuildHistogram()
                   .Name("mg_job_run_seconds")
                   .Help("Wall time of job runs that ended (any outcome), by "
                         "job method.")
                   .Register(registry_)),
      optimizer_iterations_(prometheus::BuildCounter()
                                .Name("mg_optimizer_iterations_total")
                                .Help("Optimiser steps taken by all jobs.")
                                .Register(registry_)
                                .Add({})),
      optimizer_step_(prometheus::BuildHistogram()
                          .Name("mg_optimizer_step_seconds")
                          .Help("Wall time of one optimiser step.")
                          .Register(registry_)
                          .Add({}, kStepBuckets)),
      nonfinite_events_(prometheus::BuildCounter()
                            .Name("mg_nonfinite_events_total")
                            .Help("Non-finite losses or gradients recovered "
                                  "from by the optimiser.")
                            .Register(registry_)
                            .Add({})),
      grpc_requests_(prometheus::BuildCounter()
                         .Name("mg_grpc_requests_total")
                         .Help("gRPC requests by method and status code.")
                         .Register(registry_)),
      upload_bytes_(prometheus::BuildCounter()
                        .Name("mg_upload_bytes_total")
                        .Help("Bytes of job input received.")
                        .Register(registry_)
                        .Add({})),
      auth_failures_(prometheus::BuildCounter()
                         .Name("mg_auth_failures_total")
                         .Help("Calls refused for a missing, malformed or "
                               "unknown bearer token.")
                         .Register(registry_)
                         .Add({})),
      uploads_in_flight_(prometheus::BuildGauge()
                             .Name("mg_uploads_in_flight")
                             .Help("SubmitJob uploads being received.")
                             .Register(registry_)
                             .Add({})),
      staging_bytes_(prometheus::BuildGauge()
                         .Name("mg_upload_staging_bytes")
                         .Help("Bytes of unfinished uploads in staging.")
                         .Register(registry_)
                         .Add({})),
      job_loss_(prometheus::BuildGauge()
                    .Name(kJobLoss)
                    .Help(kJobLossHelp)
                    .Register(registry_)) {
  for (const char* s : kStates) jobs(s);
  for (const char* o : kOutcomes) jobs_finished(o);
  for (const char* s : kStages) stage_duration(s);
  for (const char* m : kJobMethods) {
    queue_wait(m);
    job_run(m);
  }
  for (const char* rpc : kRpcs) {
    grpc_requests_.Add({{"method", rpc}, {"code", "OK"}});
  }
  // Through a message of the file, so that its descriptor is linked in.
  if (const auto* service =
          materialgan::v1::Job::descriptor()->file()->FindServiceByName(
              "MaterialGan")) {
    grpc_server_.AddService(*service);
  }
  prometheus::BuildGauge()
      .Name("mg_build_info")
      .Help("Build information; the value is always 1.")
      .Register(registry_)
      .Add({{"version", version}, {"model_hash", model_hash}})
      .Set(1);
}

std::string ServiceMetrics::Exposition() const {
  {
    std::lock_guard<std::mutex> lock(busy_mu_);
    AccrueBusyTimeLocked(Clock::now());
  }
  std::vector<prometheus::MetricFamily> families = registry_.Collect();
  for (const auto& [name, help] : sparse_families_) {
    const bool present = std::any_of(
        families.begin(), families.end(),
        [&](const prometheus::MetricFamily& f) { return f.name == name; });
    if (!present) {
      families.push_back({name, help, prometheus::MetricType::Gauge, {}});
    }
  }
  for (prometheus::MetricFamily& f : process_.Collect()) {
    families.push_back(std::move(f));
  }
  return prometheus::TextSerializer().Serialize(families);
}

void ServiceMetrics::AccrueBusyTimeLocked(Clock::time_point now) const {
  const double seconds =
      std::chrono::duration<double>(now - busy_since_).count();
  worker_busy_seconds_.Increment(busy_ * seconds);
  busy_since_ = now;
}

void ServiceMetrics::WorkerStarted() {
  std::lock_guard<std::mutex> lock(busy_mu_);
  AccrueBusyTimeLocked(Clock::now());
  ++busy_;
  workers_busy_.Set(busy_);
}

void ServiceMetrics::WorkerFinished() {
  std::lock_guard<std::mutex> lock(busy_mu_);
  AccrueBusyTimeLocked(Clock::now());
  busy_ = std::max(0, busy_ - 1);
  workers_busy_.Set(busy_);
}

prometheus::Histogram& ServiceMetrics::stage_duration(
    const std::string& stage) {
  return stage_duration_.Add({{"stage", stage}}, kJobBuckets);
}

prometheus::Histogram& ServiceMetrics::queue_wait(const std::string& method) {
  return queue_wait_.Add({{"method", method}}, kWaitBuckets);
}

prometheus::Histogram& ServiceMetrics::job_run(const std::string& method) {
  return job_run_.Add({{"method", method}}, kJobBuckets);
}

void ServiceMetrics::ObserveRpc(const std::string& method,
                                const std::string& code) {
  grpc_requests_.Add({{"method", method}, {"code", code}}).Increment();
}

// "job_id", not "job": Prometheus sets "job" to the scrape job on every
// series and would rename ours to exported_job.
void ServiceMetrics::SetJobLoss(const std::string& job_id,
                                const std::string& term, double value) {
  job_loss_.Add({{"job_id", job_id}, {"term", term}}).Set(value);
}

void ServiceMetrics::ClearJobLoss(const std::string& job_id) {
  for (const char* term : {"mse", "vgg", "total"}) {
    const prometheus::Labels labels = {{"job_id", job_id}, {"term", term}};
    if (job_loss_.Has(labels)) job_loss_.Remove(&job_loss_.Add(labels));
  }
}

}  // namespace mg::server
