#include "server/api/server_info.h"

#include <algorithm>

#include "core/engine/sha256.h"
#include "server/jobs/admission.h"
#include "server/jobs/job_options.h"

namespace mg::server {

std::string ModelHash(const std::string& model_fingerprint) {
  return model_fingerprint.empty() ? "" : Sha256Hex(model_fingerprint);
}

pb::ServerInfo MakeServerInfo(const ServerConfig& config,
                              const UploadLimits& upload_limits,
                              const std::vector<pb::ModelFile>& model_files,
                              const std::string& model_fingerprint) {
  const AdmissionLimits admission = AdmissionLimitsFor(config);
  pb::ServerInfo info;
  info.set_version(config.version);
  for (const pb::ModelFile& f : model_files) *info.add_model_files() = f;
  info.set_model_hash(ModelHash(model_fingerprint));
  info.add_methods(pb::PERPIXEL);
  if (!model_fingerprint.empty()) info.add_methods(pb::MATERIALGAN);
  for (int mode = pb::ADAPTIVE; mode <= pb::CONST; ++mode) {
    if (pb::InitMode_IsValid(mode)) {
      info.add_init_modes(static_cast<pb::InitMode>(mode));
    }
  }
  info.set_store(config.shared_store() ? "postgresql" : "sqlite");
  info.set_replica(config.replica);
  info.set_device(config.device);

  pb::ServerLimits* limits = info.mutable_limits();
  limits->set_max_images(upload_limits.max_images);
  // One file can be as large as the whole upload.
  limits->set_max_file_bytes(upload_limits.max_bytes);
  limits->set_max_upload_bytes(upload_limits.max_bytes);
  limits->set_max_pixels(upload_limits.max_pixels);
  const int max_resolution =
      admission.limit_resolution > 0
          ? std::min(kMaxResolution, admission.limit_resolution)
          : kMaxResolution;
  for (int r = kMinResolution; r <= max_resolution; r *= 2) {
    limits->add_resolutions(r);
  }
  limits->set_max_iterations(
      admission.limit_iterations > 0
          ? std::min(kMaxIterations, admission.limit_iterations)
          : kMaxIterations);
  limits->set_max_time_budget_s(admission.limit_time_budget_s);  // 0: none
  limits->set_max_job_memory_bytes(admission.max_job_memory);
  limits->set_max_label_bytes(upload_limits.max_label_bytes);
  limits->set_max_idempotency_key_bytes(
      upload_limits.max_idempotency_key_bytes);
  // At least one photo must be left to fit.
  limits->set_max_holdout(upload_limits.max_images - 1);
  limits->set_max_turntable_frames(kMaxTurntableFrames);
  return info;
}

Status AddQuotas(const ServerConfig& config, JobStore* store,
                 const std::string& tenant, pb::ServerInfo* info) {
  MG_ASSIGN_OR_RETURN(auto mine, store->CountByState(tenant));
  MG_ASSIGN_OR_RETURN(int64_t stored, store->StoredBytes(tenant));
  MG_ASSIGN_OR_RETURN(auto all, store->CountByState(""));
  pb::TenantQuota* quota = info->mutable_quota();
  quota->set_tenant(tenant);
  quota->set_max_active_jobs(config.tenant_max_queued);
  quota->set_active_jobs(mine[pb::QUEUED] + mine[pb::RUNNING]);
  quota->set_max_stored_bytes(config.tenant_max_bytes);
  quota->set_stored_bytes(stored);
  quota->set_max_uploads(config.tenant_max_uploads);
  quota->set_max_staging_bytes(config.tenant_max_staging_bytes);
  quota->set_max_watchers(config.tenant_max_watchers);
  quota->set_max_watchers_per_job(config.job_max_watchers);
  pb::QueueLimits* queue = info->mutable_queue();
  queue->set_max_queued_jobs(config.queue_limit);
  queue->set_queued_jobs(all[pb::QUEUED]);
  queue->set_max_uploads(config.max_uploads);
  queue->set_max_staging_bytes(config.max_staging_bytes);
  queue->set_workers(config.workers);
  return OkStatus();
}

}  // namespace mg::server
