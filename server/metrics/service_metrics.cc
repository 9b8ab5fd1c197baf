#include "server/metrics/service_metrics.h"

namespace mg::server {

namespace {

// Jobs last from seconds (tiny per-pixel runs) to hours (MaterialGAN on CPU).
const prom::BucketBoundaries kJobBuckets = {1,   5,   15,   30,   60,   120,
                                            300, 600, 1200, 1800, 3600, 7200};
// One optimiser step: milliseconds (per-pixel) to seconds (GAN on CPU).
const prom::BucketBoundaries kStepBuckets = {
    0.001, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10};

const char* const kStates[] = {"queued", "running", "succeeded", "failed",
                               "cancelled"};
const char* const kOutcomes[] = {"succeeded", "failed", "cancelled"};
const char* const kStages[] = {"decode", "register", "optimise",
                               "trial",  "refine",   "write"};
const char* const kMethods[] = {
    "SubmitJob", "WatchJob",        "GetJob",    "ListJobs",
    "CancelJob", "DownloadResults", "DeleteJob", "DeleteTenantData"};

}  // namespace

ServiceMetrics::ServiceMetrics(const std::string& version)
    : jobs_(prom::BuildGauge()
                .Name("mg_jobs")
                .Help("Jobs in the store by state.")
                .Register(registry_)),
      jobs_finished_(
          prom::BuildCounter()
              .Name("mg_jobs_finished_total")
              .Help("Jobs that reached a terminal state, by outcome.")
              .Register(registry_)),
      queue_depth_(prom::BuildGauge()
                       .Name("mg_queue_depth")
                       .Help("Jobs waiting for a worker.")
                       .Register(registry_)
                       .Add({})),
      workers_(prom::BuildGauge()
                   .Name("mg_workers")
                   .Help("Worker threads in the pool.")
                   .Register(registry_)
                   .Add({})),
      workers_busy_(prom::BuildGauge()
                        .Name("mg_workers_busy")
                        .Help("Workers running a job.")
                        .Register(registry_)
                        .Add({})),
      job_duration_(prom::BuildHistogram()
                        .Name("mg_job_duration_seconds")
                        .Help("Wall time of finished job runs.")
                        .Register(registry_)
                        .Add({}, kJobBuckets)),
      stage_duration_(prom::BuildHistogram()
                          .Name("mg_stage_duration_seconds")
                          .Help("Wall time of pipeline stages.")
                          .Register(registry_)),
      optimizer_iterations_(prom::BuildCounter()
                                .Name("mg_optimizer_iterations_total")
                                .Help("Optimiser steps taken by all jobs.")
                                .Register(registry_)
                                .Add({})),
      optimizer_step_(prom::BuildHistogram()
                          .Name("mg_optimizer_step_seconds")
                          .Help("Wall time of one optimiser step.")
                          .Register(registry_)
                          .Add({}, kStepBuckets)),
      nonfinite_events_(prom::BuildCounter()
                            .Name("mg_nonfinite_events_total")
                            .Help("Non-finite losses or gradients recovered "
                                  "from by the optimiser.")
                            .Register(registry_)
                            .Add({})),
      grpc_requests_(prom::BuildCounter()
                         .Name("mg_grpc_requests_total")
                         .Help("gRPC requests by method and status code.")
                         .Register(registry_)),
      upload_bytes_(prom::BuildCounter()
                        .Name("mg_upload_bytes_total")
                        .Help("Bytes of job input received.")
                        .Register(registry_)
                        .Add({})),
      job_loss_(prom::BuildGauge()
                    .Name("mg_job_loss")
                    .Help("Latest loss terms of running jobs.")
                    .Register(registry_)) {
  for (const char* s : kStates) jobs(s);
  for (const char* o : kOutcomes) jobs_finished(o);
  for (const char* s : kStages) stage_duration(s);
  for (const char* m : kMethods) grpc_requests(m, "OK");
  prom::BuildGauge()
      .Name("mg_build_info")
      .Help("Build information; the value is always 1.")
      .Register(registry_)
      .Add({{"version", version}})
      .Set(1);
}

prom::Histogram& ServiceMetrics::stage_duration(const std::string& stage) {
  return stage_duration_.Add({{"stage", stage}}, kJobBuckets);
}

// "job_id", not "job": Prometheus sets "job" to the scrape job on every
// series and would rename ours to exported_job.
void ServiceMetrics::SetJobLoss(const std::string& job_id,
                                const std::string& term, double value) {
  job_loss_.Add({{"job_id", job_id}, {"term", term}}).Set(value);
}

void ServiceMetrics::ClearJobLoss(const std::string& job_id) {
  for (const char* term : {"mse", "vgg", "total"}) {
    job_loss_.Remove({{"job_id", job_id}, {"term", term}});
  }
}

}  // namespace mg::server
