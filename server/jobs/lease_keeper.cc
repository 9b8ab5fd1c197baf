#include "server/jobs/lease_keeper.h"

#include <spdlog/spdlog.h>

#include <cstdlib>
#include <cstring>

namespace mg::server {

namespace {

// Test hook (tests/service/lease_loss_test.cc): MG_FAULT_INJECTION=
// renewal-fails makes every renewal fail while the replica stays alive, as
// a store out of reach would.
bool RenewalsFailForTests() {
  const char* fault = std::getenv("MG_FAULT_INJECTION");
  return fault && std::strcmp(fault, "renewal-fails") == 0;
}

}  // namespace

LeaseKeeper::LeaseKeeper(JobStore* store, double lease_seconds,
                         JobStore::CrashVerdict quarantine,
                         std::function<void(const JobRecord&)> on_requeued)
    : store_(store),
      lease_ms_(static_cast<int64_t>(lease_seconds * 1000)),
      quarantine_(std::move(quarantine)),
      on_requeued_(std::move(on_requeued)),
      renewals_fail_(RenewalsFailForTests()),
      last_renewed_(std::chrono::steady_clock::now()) {
  thread_ = std::thread([this] { Loop(); });
}

LeaseKeeper::~LeaseKeeper() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  thread_.join();
}

void LeaseKeeper::Track(const LeaseRef& lease, OnVerdict on_verdict) {
  std::lock_guard<std::mutex> lock(mu_);
  tracked_[{lease.id, lease.attempt}] = std::move(on_verdict);
}

void LeaseKeeper::Untrack(const LeaseRef& lease) {
  std::lock_guard<std::mutex> lock(mu_);
  tracked_.erase({lease.id, lease.attempt});
}

void LeaseKeeper::Loop() {
  const auto period = std::chrono::milliseconds(lease_ms_ / 3);
  auto next = std::chrono::steady_clock::now();
  int64_t generation = store_->WaitForChange(-1, std::chrono::milliseconds(0));
  while (true) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (stop_) return;
    }
    const auto now = std::chrono::steady_clock::now();
    if (now >= next) {
      RenewOnce();
      StatusOr<std::vector<JobRecord>> requeued =
          store_->RequeueExpired(quarantine_);
      for (const JobRecord& r :
           requeued.ok() ? *requeued : std::vector<JobRecord>()) {
        spdlog::warn(
            "job {}: its replica stopped renewing the lease; {}", r.job.id(),
            r.job.state() == pb::QUEUED ? "queued again" : "quarantined");
        on_requeued_(r);
      }
      next = now + period;
    }
    // A change (a cancel through another replica) renews early: the
    // renewal reports cancel requests.
    const auto wait = std::min<std::chrono::steady_clock::duration>(
        next - std::chrono::steady_clock::now(),
        std::chrono::milliseconds(250));
    int64_t seen = store_->WaitForChange(
        generation,
        std::chrono::duration_cast<std::chrono::milliseconds>(wait));
    if (seen != generation) {
      generation = seen;
      bool any;
      {
        std::lock_guard<std::mutex> lock(mu_);
        any = !tracked_.empty();
      }
      if (any &&
          std::chrono::steady_clock::now() - last_renewed_ >= kMinRenewGap) {
        RenewOnce();
      }
    }
  }
}

void LeaseKeeper::RenewOnce() {
  std::vector<LeaseRef> leases;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& [key, cb] : tracked_) {
      leases.push_back({key.first, key.second});
    }
  }
  StatusOr<std::vector<LeaseCheck>> checks =
      renewals_fail_ ? StatusOr<std::vector<LeaseCheck>>(
                           AbortedError("renewal refused (injected fault)"))
                     : store_->Renew(leases, lease_ms_);
  std::vector<std::pair<OnVerdict, Verdict>> verdicts;
  {
    std::lock_guard<std::mutex> lock(mu_);
    const auto now = std::chrono::steady_clock::now();
    if (!checks.ok()) {
      // Unrenewed leases expire on the database's clock; stop the runs
      // before another replica can take them over.
      if (now - last_renewed_ <
          std::chrono::milliseconds(lease_ms_ - lease_ms_ / 3)) {
        spdlog::warn("cannot renew leases: {}", checks.status().message());
        return;
      }
      spdlog::error("leases not renewed for {} ms: stopping {} run(s): {}",
                    lease_ms_ - lease_ms_ / 3, tracked_.size(),
                    checks.status().message());
      for (auto& [key, cb] : tracked_) {
        verdicts.emplace_back(cb, Verdict::kLost);
      }
      tracked_.clear();
    } else {
      last_renewed_ = now;
      for (const LeaseCheck& c : *checks) {
        auto it = tracked_.find({c.id, c.attempt});
        if (it == tracked_.end()) continue;
        if (!c.held) {
          verdicts.emplace_back(it->second, Verdict::kLost);
          tracked_.erase(it);
        } else if (c.cancel_requested) {
          verdicts.emplace_back(it->second, Verdict::kCancelRequested);
        }
      }
    }
  }
  for (auto& [cb, verdict] : verdicts) cb(verdict);
}

}  // namespace mg::server
