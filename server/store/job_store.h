// Durable job metadata and the job queue behind one interface, implemented
// by the embedded SQLite file (one server) and by PostgreSQL (replicas
// sharing it): workers claim jobs under leases, cancels reach the holder of
// a job's lease, and the store keeps every job's events.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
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
  int64_t version = 0;  // row version, bumped by every write (Update)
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

// A lease this replica holds: a job's attempt. Two attempts of one job may
// run on one replica at once (the older one's lease lost and not yet
// stopped); only the newer one's lease is held.
struct LeaseRef {
  std::string id;
  int attempt = 0;
};

// A held lease after a renewal.
struct LeaseCheck {
  std::string id;
  int attempt = 0;
  bool held = false;              // false: expired or taken; stop the run
  bool cancel_requested = false;  // someone asked to cancel the job
};

class JobStore {
 public:
  virtual ~JobStore() = default;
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
  // Replaces the stored record with the same id (NOT_FOUND if absent). For
  // a job this store instance claimed, only while its lease on the
  // record's attempt (job.attempts) holds; ABORTED otherwise.
  virtual Status Update(const JobRecord& record) = 0;
  // Update that runs `before_commit` once the write has passed its checks
  // and before it commits; its error rolls the write back. While it runs no
  // other attempt of a claimed job can start: a run promotes its files
  // there (server/jobs/attempt_files.h).
  using BeforeCommit = std::function<Status()>;
  virtual Status Update(const JobRecord& record,
                        const BeforeCommit& before_commit) = 0;
  virtual StatusOr<JobRecord> Get(const std::string& id) = 0;
  // A trivial query: UNAVAILABLE while the database cannot be reached
  // (readiness, server/app/readiness.h).
  virtual Status Ping() = 0;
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

  // --- The queue. Each store instance acts for one named server (replica).
  virtual const std::string& replica() const = 0;
  // Takes this replica's name; FAILED_PRECONDITION while a live replica
  // (one that renewed within `lease_ms`) holds it. Jobs a previous process
  // of this name left RUNNING lose their lease now (RequeueExpired).
  virtual Status RegisterReplica(int64_t lease_ms) = 0;
  virtual Status RetireReplica() = 0;

  // The oldest QUEUED job, now RUNNING on this replica (attempts + 1) under
  // a lease of `lease_ms`; nullopt when the queue is empty. Later updates of
  // the job by this store commit only while the lease is this replica's.
  virtual StatusOr<std::optional<JobRecord>> Claim(int64_t lease_ms) = 0;
  // Extends this replica's registration and its `leases` that it still
  // holds; a check per lease, in order.
  virtual StatusOr<std::vector<LeaseCheck>> Renew(
      const std::vector<LeaseRef>& leases, int64_t lease_ms) = 0;
  // For a job whose server died while running it: updates job.crashes and,
  // at the crash limit, makes the record FAILED and returns true
  // (QuarantineIfCrashLoop, server/jobs/quarantine.h).
  using CrashVerdict = std::function<bool(JobRecord*)>;
  // RUNNING jobs whose lease expired (their server died) go back to QUEUED,
  // or stay as `quarantine` made them when it returns true. Returns the
  // changed records.
  virtual StatusOr<std::vector<JobRecord>> RequeueExpired(
      const CrashVerdict& quarantine) = 0;
  // Asks whichever replica runs `id` to cancel it at its next step.
  virtual Status RequestCancel(const std::string& id) = 0;

  // Appends events in order; the store numbers them per job (JobEvent.seq),
  // so a job resumed by another replica continues its sequence.
  virtual Status AppendEvents(
      const std::vector<std::pair<std::string, pb::JobEvent>>& events) = 0;
  virtual StatusOr<std::vector<pb::JobEvent>> Events(const std::string& id,
                                                     int64_t after_seq,
                                                     int limit) = 0;
  // Blocks until something changed in the store (a write through any
  // instance) since generation `seen`, or `timeout` passed; returns the
  // current generation.
  virtual int64_t WaitForChange(int64_t seen,
                                std::chrono::milliseconds timeout) = 0;

  // Whether this replica leads the metrics: it alone exports the store's
  // job gauges, so that a sum over replicas counts each job once.
  virtual StatusOr<bool> HoldMetricsLeadership() = 0;
};

}  // namespace mg::server
