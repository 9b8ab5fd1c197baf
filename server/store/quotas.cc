#include "server/store/quotas.h"

#include <string>

#include "server/util/error_reason.h"

namespace mg::server {

Status CheckQuotas(const StoreQuotas& limits, const QuotaUsage& usage,
                   bool queued, int64_t incoming_bytes) {
  if (queued && limits.queue_limit > 0 && usage.queued >= limits.queue_limit) {
    return Refusal(
        Reason::kQueueFull,
        "queue is full (" + std::to_string(usage.queued) +
            " jobs waiting, --queue-limit " +
            std::to_string(limits.queue_limit) + "); retry later",
        LimitMetadata("--queue-limit", limits.queue_limit, usage.queued));
  }
  if (queued && limits.tenant_max_active > 0 &&
      usage.tenant_active >= limits.tenant_max_active) {
    return Refusal(
        Reason::kTenantQuota,
        "tenant quota: " + std::to_string(usage.tenant_active) +
            " jobs queued or running (--tenant-max-queued " +
            std::to_string(limits.tenant_max_active) +
            "); wait for some to finish or cancel them",
        LimitMetadata("--tenant-max-queued", limits.tenant_max_active,
                      usage.tenant_active));
  }
  if (limits.tenant_max_bytes > 0 &&
      usage.tenant_bytes + incoming_bytes > limits.tenant_max_bytes) {
    return Refusal(
        Reason::kTenantStorageQuota,
        "tenant storage quota: " + std::to_string(usage.tenant_bytes) +
            " bytes stored + " + std::to_string(incoming_bytes) +
            " for this job exceeds " + std::to_string(limits.tenant_max_bytes) +
            " (--tenant-max-bytes); delete old jobs first",
        LimitMetadata("--tenant-max-bytes", limits.tenant_max_bytes,
                      usage.tenant_bytes + incoming_bytes));
  }
  return OkStatus();
}

}  // namespace mg::server
