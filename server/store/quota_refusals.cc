#include "server/store/quota_refusals.h"

#include <string>

#include "server/util/error_reason.h"

namespace mg::server {

Status QueueFullRefusal(int64_t queued, int64_t limit) {
  return Refusal(Reason::kQueueFull,
                 "queue is full (" + std::to_string(queued) +
                     " jobs waiting, --queue-limit " + std::to_string(limit) +
                     "); retry later",
                 LimitMetadata("--queue-limit", limit, queued));
}

Status TenantQuotaRefusal(int64_t active, int64_t limit) {
  return Refusal(Reason::kTenantQuota,
                 "tenant quota: " + std::to_string(active) +
                     " jobs queued or running (--tenant-max-queued " +
                     std::to_string(limit) +
                     "); wait for some to finish or cancel them",
                 LimitMetadata("--tenant-max-queued", limit, active));
}

Status TenantStorageRefusal(int64_t stored, int64_t incoming, int64_t limit) {
  return Refusal(Reason::kTenantStorageQuota,
                 "tenant storage quota: " + std::to_string(stored) +
                     " bytes stored + " + std::to_string(incoming) +
                     " for this job exceeds " + std::to_string(limit) +
                     " (--tenant-max-bytes); delete old jobs first",
                 LimitMetadata("--tenant-max-bytes", limit, stored + incoming));
}

}  // namespace mg::server
