// The materialgan.v1.MaterialGan service: authenticates each call, scopes
// it to the caller's tenant and delegates job work to the Scheduler.
#pragma once

#include <string>
#include <vector>

#include "materialgan/v1/materialgan.grpc.pb.h"
#include "server/api/auth.h"
#include "server/api/watcher_gate.h"
#include "server/config.h"
#include "server/events/event_hub.h"
#include "server/jobs/scheduler.h"
#include "server/metrics/service_metrics.h"
#include "server/store/job_store.h"
#include "server/upload/decode_gate.h"
#include "server/upload/upload_gate.h"
#include "server/upload/upload_receiver.h"
#include "server/util/log_budget.h"

namespace mg::server {

struct ServiceDeps {
  const ServerConfig* config;
  JobStore* store;
  EventHub* hub;
  ServiceMetrics* metrics;
  Scheduler* scheduler;
  const TokenAuth* auth;
  // The loaded model's files, one "role sha256" line each (generator
  // first); empty when the server has no model (per-pixel only).
  std::string model_fingerprint;
  std::vector<pb::ModelFile> model_files;  // for GetServerInfo
};

class MaterialGanService final : public pb::MaterialGan::Service {
 public:
  explicit MaterialGanService(const ServiceDeps& deps)
      : d_(deps),
        uploads_(UploadGateLimits(*deps.config)),
        watchers_(
            {deps.config->tenant_max_watchers, deps.config->job_max_watchers}),
        decodes_(AdmissionLimitsFor(*deps.config).max_job_memory, kDecodeWait) {
  }

  grpc::Status SubmitJob(grpc::ServerContext* ctx,
                         grpc::ServerReader<pb::SubmitJobRequest>* reader,
                         pb::Job* reply) override;
  grpc::Status WatchJob(grpc::ServerContext* ctx,
                        const pb::WatchJobRequest* request,
                        grpc::ServerWriter<pb::JobEvent>* writer) override;
  grpc::Status GetJob(grpc::ServerContext* ctx,
                      const pb::GetJobRequest* request,
                      pb::Job* reply) override;
  grpc::Status ListJobs(grpc::ServerContext* ctx,
                        const pb::ListJobsRequest* request,
                        pb::ListJobsResponse* reply) override;
  grpc::Status CancelJob(grpc::ServerContext* ctx,
                         const pb::CancelJobRequest* request,
                         pb::Job* reply) override;
  grpc::Status DownloadResults(
      grpc::ServerContext* ctx, const pb::DownloadResultsRequest* request,
      grpc::ServerWriter<pb::FileChunk>* writer) override;
  grpc::Status DeleteJob(grpc::ServerContext* ctx,
                         const pb::DeleteJobRequest* request,
                         pb::DeleteJobResponse* reply) override;
  grpc::Status DeleteTenantData(grpc::ServerContext* ctx,
                                const pb::DeleteTenantDataRequest* request,
                                pb::DeleteTenantDataResponse* reply) override;
  grpc::Status GetServerInfo(grpc::ServerContext* ctx,
                             const pb::GetServerInfoRequest* request,
                             pb::ServerInfo* reply) override;

 private:
  // Authenticates, runs `body(tenant)` and counts the call by method and
  // final code.
  template <typename Body>
  grpc::Status Handle(const char* method, grpc::ServerContext* ctx,
                      Body&& body);
  StatusOr<JobRecord> OwnedJob(const std::string& tenant,
                               const std::string& id);
  Status Submit(grpc::ServerContext* ctx,
                grpc::ServerReader<pb::SubmitJobRequest>* reader,
                const std::string& tenant, pb::Job* reply);
  // The uploaded files as the job will read them (decoded one at a time).
  Status CheckUploadedFiles(const pb::SubmitHeader& header,
                            const std::string& dir);
  Status UploadIdleError() const;
  static Status KeyTakenError(const JobRecord& holder);
  static UploadGate::Limits UploadGateLimits(const ServerConfig& config);
  // Sends the events with seq > after_seq.
  Status Watch(grpc::ServerContext* ctx, const JobRecord& record,
               int64_t after_seq, grpc::ServerWriter<pb::JobEvent>* writer);
  Status Download(grpc::ServerContext* ctx, const JobRecord& record,
                  bool final_only, grpc::ServerWriter<pb::FileChunk>* writer);

  UploadLimits upload_limits() const;

  // Logs the refusal `s` of the call, failed authentications within
  // auth_log_'s budget.
  void LogRefusal(const Status& s);

  ServiceDeps d_;
  UploadGate uploads_;
  WatcherGate watchers_;
  // Uploads waiting for others' decodes give up after this long.
  static constexpr std::chrono::milliseconds kDecodeWait{60'000};
  DecodeGate decodes_;
  LogBudget auth_log_{std::chrono::seconds(10)};
};

}  // namespace mg::server
