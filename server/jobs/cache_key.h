// Result-cache keys. Identical submissions share one result; the key is per
// tenant (one tenant never sees another's results) and, for jobs that use
// the model, per model files, so upgraded weights never answer with the old
// weights' result. Per-pixel results do not depend on the model and survive
// an upgrade.
#pragma once

#include <string>

#include "server/store/job_store.h"

namespace mg::server {

// "<submission hash>" or, for jobs that use the model,
// "<submission hash>@<model hash>".
std::string CacheKey(const JobRecord& record, const std::string& content_hash,
                     const std::string& model_fingerprint);

// The key of the same submission run by the model with this fingerprint: a
// job queued under one model and run after a restart on another is cached
// under the model that actually produced its result.
std::string RekeyForModel(const std::string& key,
                          const std::string& model_fingerprint);

}  // namespace mg::server
