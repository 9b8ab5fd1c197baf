// GetServerInfo's answer: what this server runs (version, model files,
// methods, init modes), every limit it enforces on a submission and the
// caller's quotas, read from the same configuration the checks use.
#pragma once

#include <string>
#include <vector>

#include "materialgan/v1/materialgan.pb.h"
#include "server/config.h"
#include "server/store/job_store.h"
#include "server/upload/upload_receiver.h"

namespace mg::server {

namespace pb = ::materialgan::v1;

// ServerInfo.model_hash: SHA-256 of the model fingerprint (one "role sha256"
// line per loaded file, as the result cache keys on); empty without a model.
std::string ModelHash(const std::string& model_fingerprint);

// The caps on options come from AdmissionLimitsFor(config) where set
// (server/jobs/admission.h), else from ValidateJobOptions' bounds.
pb::ServerInfo MakeServerInfo(const ServerConfig& config,
                              const UploadLimits& upload_limits,
                              const std::vector<pb::ModelFile>& model_files,
                              const std::string& model_fingerprint);

// Fills info->quota for `tenant` and info->queue, with what the store holds
// now; the limits are the ones Scheduler::CheckCapacity, the upload gate and
// the watcher gate apply.
Status AddQuotas(const ServerConfig& config, JobStore* store,
                 const std::string& tenant, pb::ServerInfo* info);

}  // namespace mg::server
