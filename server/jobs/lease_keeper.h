// Keeps a replica's leases on the job store (server/store/job_store.h)
// alive: renews them every third of the lease, stops a run whose lease is
// gone or that was cancelled through another replica, and sends the jobs of
// replicas that stopped renewing back to the queue. A watchdog of its own
// stops every run whose lease has gone two thirds of its length without a
// renewal, whether the renewal failed or is still hanging (a blocked
// connection): the run ends before the lease can pass to another replica.
#pragma once

#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "server/store/job_store.h"
#include "server/util/periodic_task.h"

namespace mg::server {

class LeaseKeeper {
 public:
  enum class Verdict {
    kLost,             // expired or taken over: stop, commit nothing
    kCancelRequested,  // cancelled through some replica: stop as cancelled
  };
  using OnVerdict = std::function<void(Verdict)>;
  // `quarantine` decides on the dead replicas' jobs (RequeueExpired);
  // `on_requeued` sees the jobs RequeueExpired changed (to publish them).
  LeaseKeeper(JobStore* store, double lease_seconds,
              JobStore::CrashVerdict quarantine,
              std::function<void(const JobRecord&)> on_requeued);
  ~LeaseKeeper();

  int64_t lease_ms() const { return lease_ms_; }
  // Watches the lease of the attempt of a job this replica just claimed.
  void Track(const LeaseRef& lease, OnVerdict on_verdict);
  void Untrack(const LeaseRef& lease);

 private:
  // Renewals after a change notification (a cancel) come at most this often.
  static constexpr auto kMinRenewGap = std::chrono::milliseconds(100);

  enum class Fault { kNone, kRenewalsFail, kRenewalsHang };
  struct Tracked {
    OnVerdict on_verdict;
    std::chrono::steady_clock::time_point renewed;  // or claimed
  };

  void Loop();
  StatusOr<std::vector<LeaseCheck>> Renew(const std::vector<LeaseRef>& leases);
  void RenewOnce();
  void StopUnrenewed();

  JobStore* store_;
  const int64_t lease_ms_;
  const JobStore::CrashVerdict quarantine_;
  std::function<void(const JobRecord&)> on_requeued_;
  const Fault fault_;  // the test hooks in lease_keeper.cc
  std::mutex mu_;
  std::condition_variable stopping_;
  // By (job, attempt): a stale attempt's verdict never reaches a newer one.
  std::map<std::pair<std::string, int>, Tracked> tracked_;
  std::chrono::steady_clock::time_point last_renewed_;
  bool stop_ = false;
  std::thread thread_;
  // Last: it runs StopUnrenewed on the members above until destroyed.
  PeriodicTask watchdog_;
};

}  // namespace mg::server
