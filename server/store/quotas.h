// The admission quotas, checked in one place with one wording and reason
// each: by the scheduler early (Scheduler::CheckCapacity) and by each store
// in the transaction that inserts the job (JobStore::InsertAdmitted).
#pragma once

#include <cstdint>

#include "core/engine/status.h"
#include "server/store/job_store.h"

namespace mg::server {

// The store's counts the quotas are held against.
struct QuotaUsage {
  int64_t queued = 0;         // QUEUED jobs, all tenants
  int64_t tenant_active = 0;  // QUEUED + RUNNING jobs of the tenant
  int64_t tenant_bytes = 0;   // stored bytes of the tenant
};

// OK, or RESOURCE_EXHAUSTED naming the first of `limits` (0: none) that a
// job of `incoming_bytes` would exceed: QUEUE_FULL (--queue-limit),
// TENANT_QUOTA (--tenant-max-queued) or TENANT_STORAGE_QUOTA
// (--tenant-max-bytes). A job that is not queued (a cached result) counts
// for its bytes only.
Status CheckQuotas(const StoreQuotas& limits, const QuotaUsage& usage,
                   bool queued, int64_t incoming_bytes);

}  // namespace mg::server
