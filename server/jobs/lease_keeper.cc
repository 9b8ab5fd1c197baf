#include "server/jobs/lease_keeper.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>

namespace mg::server {

namespace {

// Test hooks (tests/service/lease_loss_test.cc): MG_FAULT_INJECTION=
// renewal-fails makes every renewal fail while the replica stays alive, as
// a store out of reach would; renewal-hangs blocks the first renewal call
// until shutdown, as a connection that never answers would.
bool FaultIs(const char* name) {
  const char* fault = std::getenv("MG_FAULT_INJECTION");
  return fault && std::strcmp(fault, name) == 0;
}

}  // namespace

LeaseKeeper::LeaseKeeper(JobStore* store, double lease_seconds,
                         JobStore::CrashVerdict quarantine,
                         std::function<void(const JobRecord&)> on_requeued)
    : store_(store),
      lease_ms_(static_cast<int64_t>(lease_seconds * 1000)),
      quarantine_(std::move(quarantine)),
      on_requeued_(std::move(on_requeued)),
      fault_(FaultIs("renewal-fails")   ? Fault::kRenewalsFail
             : FaultIs("renewal-hangs") ? Fault::kRenewalsHang
                                        : Fault::kNone),
      last_renewed_(std::chrono::steady_clock::now()),
      watchdog_(std::chrono::milliseconds(
                    std::clamp<int64_t>(lease_ms_ / 24, 10, 1000)),
                [this] { StopUnrenewed(); }) {
  thread_ = std::thread([this] { Loop(); });
}

LeaseKeeper::~LeaseKeeper() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  stopping_.notify_all();
  thread_.join();
}

void LeaseKeeper::Track(const LeaseRef& lease, OnVerdict on_verdict) {
  std::lock_guard<std::mutex> lock(mu_);
  tracked_[{lease.id, lease.attempt}] = {std::move(on_verdict),
                                         std::chrono::steady_clock::now()};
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

StatusOr<std::vector<LeaseCheck>> LeaseKeeper::Renew(
    const std::vector<LeaseRef>& leases) {
  switch (fault_) {
    case Fault::kRenewalsFail:
      return AbortedError("renewal refused (injected fault)");
    case Fault::kRenewalsHang: {
      std::unique_lock<std::mutex> lock(mu_);
      stopping_.wait(lock, [this] { return stop_; });
      return AbortedError("renewal hung until shutdown (injected fault)");
    }
    case Fault::kNone:
      break;
  }
  return store_->Renew(leases, lease_ms_);
}

void LeaseKeeper::RenewOnce() {
  std::vector<LeaseRef> leases;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& [key, t] : tracked_) {
      leases.push_back({key.first, key.second});
    }
  }
  // The lease runs from when the renewal was sent, not when it returned.
  const auto sent = std::chrono::steady_clock::now();
  StatusOr<std::vector<LeaseCheck>> checks = Renew(leases);
  if (!checks.ok()) {
    // The watchdog stops the runs once their leases are two thirds gone.
    spdlog::warn("cannot renew leases: {}", checks.status().message());
    return;
  }
  std::vector<std::pair<OnVerdict, Verdict>> verdicts;
  {
    std::lock_guard<std::mutex> lock(mu_);
    last_renewed_ = std::chrono::steady_clock::now();
    for (const LeaseCheck& c : *checks) {
      auto it = tracked_.find({c.id, c.attempt});
      if (it == tracked_.end()) continue;
      if (!c.held) {
        verdicts.emplace_back(it->second.on_verdict, Verdict::kLost);
        tracked_.erase(it);
        continue;
      }
      it->second.renewed = std::max(it->second.renewed, sent);
      if (c.cancel_requested)
        verdicts.emplace_back(it->second.on_verdict, Verdict::kCancelRequested);
    }
  }
  for (auto& [cb, verdict] : verdicts) cb(verdict);
}

// Unrenewed leases expire on the database's clock; a run must end before
// another replica can take its job over, even while a renewal hangs.
void LeaseKeeper::StopUnrenewed() {
  const auto limit = std::chrono::milliseconds(lease_ms_ - lease_ms_ / 3);
  std::vector<OnVerdict> lost;
  {
    std::lock_guard<std::mutex> lock(mu_);
    const auto now = std::chrono::steady_clock::now();
    for (auto it = tracked_.begin(); it != tracked_.end();) {
      if (now - it->second.renewed < limit) {
        ++it;
        continue;
      }
      lost.push_back(std::move(it->second.on_verdict));
      it = tracked_.erase(it);
    }
  }
  if (lost.empty()) return;
  spdlog::error("leases not renewed for {} ms: stopping {} run(s)",
                limit.count(), lost.size());
  for (auto& cb : lost) cb(Verdict::kLost);
}

}  // namespace mg::server
