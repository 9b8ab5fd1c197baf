// Durable job metadata behind an interface: the embedded SQLite store is the
// default; a shared database can implement the same calls for replicas.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/engine/status.h"
#include "materialgan/v1/materialgan.pb.h"

namespace mg::server {

namespace pb = ::materialgan::v1;

struct JobRecord {
  pb::Job job;  // id, state, options, times, summary: what clients see
  std::string tenant;
  pb::RawPhotos raw_photos;  // meaningful when job.raw_photos()
  std::string idempotency_key;
  std::string cache_key;     // hash of tenant, options and input bytes
  int64_t stored_bytes = 0;  // input + output on disk
  int64_t seq = 0;           // submission order, assigned by Insert
  // What the idempotency key stands for ("<header hash>:<content hash>",
  // server/api/request_hash.h): a resubmission must match it.
  std::string request_hash;
  int64_t version = 0;  // row version of a shared store (PgJobStore::Update)
};

struct JobQuery {
  std::string tenant;                // empty: every tenant
  std::vector<pb::JobState> states;  // empty: every state
  int64_t before_seq = 0;            // > 0: only older jobs (paging)
  int64_t finished_before_ms = 0;    // > 0: terminal jobs finished before
  std::string label;                 // non-empty: only jobs with this label
  int64_t updated_after_ms = 0;      // > 0: only jobs updated later
  int limit = 0;                     // 0: no limit
  bool oldest_first = false;
};

// Quotas InsertAdmitted checks in its transaction; 0 = none.
struct StoreQuotas {
  int64_t queue_limit = 0;        // QUEUED jobs, all tenants
  int64_t tenant_max_active = 0;  // QUEUED + RUNNING jobs of the tenant
  int64_t tenant_max_bytes = 0;   // stored bytes of the tenant, this job's too
};

class ClusterStore;

class JobStore {
 public:
  virtual ~JobStore() = default;
  // Non-null when many replicas share this store (server/store/
  // cluster_store.h): the queue and the event log then live in the store.
  virtual ClusterStore* cluster() { return nullptr; }
  // Assigns record->seq. ALREADY_EXISTS when the id is taken. Every write
  // (Insert, InsertAdmitted, Update) stamps job.updated_unix_ms with its
  // time in the stored copy (ListJobs filters on it).
  virtual Status Insert(JobRecord* record) = 0;
  // One transaction: when another job of record->tenant holds its
  // non-empty idempotency key, returns that job and writes nothing (racing
  // inserts included); else checks `limits` (the job counts only for a
  // QUEUED record), RESOURCE_EXHAUSTED naming the one exceeded, and inserts
  // as Insert does, returning nullopt.
  virtual StatusOr<std::optional<JobRecord>> InsertAdmitted(
      JobRecord* record, const StoreQuotas& limits) = 0;
  // Replaces the stored record with the same id (NOT_FOUND if absent).
  virtual Status Update(const JobRecord& record) = 0;
  virtual StatusOr<JobRecord> Get(const std::string& id) = 0;
  virtual StatusOr<std::vector<JobRecord>> List(const JobQuery& query) = 0;
  virtual Status Delete(const std::string& id) = 0;
  virtual StatusOr<std::map<pb::JobState, int64_t>> CountByState(
      const std::string& tenant) = 0;  // empty tenant: all
  virtual StatusOr<int64_t> StoredBytes(const std::string& tenant) = 0;
  virtual StatusOr<std::optional<JobRecord>> FindByIdempotencyKey(
      const std::string& tenant, const std::string& key) = 0;
  // A SUCCEEDED job of `tenant` with this cache key, if any.
  virtual StatusOr<std::optional<JobRecord>> FindSucceeded(
      const std::string& tenant, const std::string& cache_key) = 0;
};

}  // namespace mg::server
