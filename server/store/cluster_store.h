// What replicas sharing one job store need beyond JobStore: a queue that
// workers claim under leases, cancels that reach the replica running a job,
// and an event log that every replica serves watchers from.
#pragma once

#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/engine/status.h"
#include "server/store/job_store.h"

namespace mg::server {

// A held lease after a renewal.
struct LeaseCheck {
  std::string id;
  bool held = false;              // false: expired or taken; stop the run
  bool cancel_requested = false;  // a replica was asked to cancel the job
};

class ClusterStore {
 public:
  virtual ~ClusterStore() = default;

  virtual const std::string& replica() const = 0;
  // Takes this replica's name; FAILED_PRECONDITION while a live replica
  // (one that renewed within `lease_ms`) holds it.
  virtual Status RegisterReplica(int64_t lease_ms) = 0;
  virtual Status RetireReplica() = 0;

  // The oldest QUEUED job, now RUNNING on this replica (attempts + 1) under
  // a lease of `lease_ms`; nullopt when the queue is empty. Later updates of
  // the job by this store commit only while the lease is this replica's.
  virtual StatusOr<std::optional<JobRecord>> Claim(int64_t lease_ms) = 0;
  // Extends this replica's registration and its leases on `ids`.
  virtual StatusOr<std::vector<LeaseCheck>> Renew(
      const std::vector<std::string>& ids, int64_t lease_ms) = 0;
  // For a job whose replica died while running it: updates job.crashes and,
  // at the crash limit, makes the record FAILED and returns true
  // (QuarantineIfCrashLoop, server/jobs/quarantine.h, reads the job's
  // progress mark, which the store does not know of).
  using CrashVerdict = std::function<bool(JobRecord*)>;
  // RUNNING jobs whose lease expired (their replica died) go back to QUEUED,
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
  // Blocks until something changed in the store (events appended, a cancel
  // requested, a job queued) since generation `seen`, or `timeout` passed;
  // returns the current generation.
  virtual int64_t WaitForChange(int64_t seen,
                                std::chrono::milliseconds timeout) = 0;

  // Whether this replica leads the cluster's metrics: it holds, or takes
  // when free, a lease that one live replica holds at a time and that ends
  // with it. The leader alone exports cluster-wide job gauges.
  virtual StatusOr<bool> HoldMetricsLeadership() = 0;
};

}  // namespace mg::server
