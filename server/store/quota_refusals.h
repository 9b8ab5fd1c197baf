// The refusals of the admission quotas, one wording and reason each, for
// the scheduler's early check and the stores' race-free one
// (JobStore::InsertAdmitted).
#pragma once

#include <cstdint>

#include "core/engine/status.h"

namespace mg::server {

// QUEUE_FULL: `queued` jobs wait, the limit (--queue-limit) is `limit`.
Status QueueFullRefusal(int64_t queued, int64_t limit);
// TENANT_QUOTA: the tenant has `active` jobs queued or running
// (--tenant-max-queued `limit`).
Status TenantQuotaRefusal(int64_t active, int64_t limit);
// TENANT_STORAGE_QUOTA: `stored` bytes plus `incoming` exceed `limit`
// (--tenant-max-bytes).
Status TenantStorageRefusal(int64_t stored, int64_t incoming, int64_t limit);

}  // namespace mg::server
