#include "server/api/watcher_gate.h"

#include "server/util/error_reason.h"

namespace mg::server {

namespace {

// Lowers `key`'s count, forgetting it at zero so the maps stay small.
void Decrement(std::map<std::string, int>* counts, const std::string& key) {
  auto it = counts->find(key);
  if (it != counts->end() && --it->second == 0) counts->erase(it);
}

}  // namespace

WatcherGate::Ticket::~Ticket() { gate_->Leave(*this); }

StatusOr<std::unique_ptr<WatcherGate::Ticket>> WatcherGate::Enter(
    const std::string& tenant, const std::string& job_id) {
  std::lock_guard<std::mutex> lock(mu_);
  const int tenant_now = per_tenant_.count(tenant) ? per_tenant_[tenant] : 0;
  if (tenant_now >= limits_.tenant_max_watchers) {
    return Refusal(Reason::kTenantWatchersBusy,
                   "this tenant has " + std::to_string(tenant_now) +
                       " WatchJob streams open, the limit per tenant "
                       "(--tenant-max-watchers); close some first",
                   LimitMetadata("--tenant-max-watchers",
                                 limits_.tenant_max_watchers, tenant_now));
  }
  const int job_now = per_job_.count(job_id) ? per_job_[job_id] : 0;
  if (job_now >= limits_.job_max_watchers) {
    return Refusal(
        Reason::kWatchersBusy,
        "job " + job_id + " has " + std::to_string(job_now) +
            " WatchJob streams open, the limit per job (--job-max-watchers)",
        LimitMetadata("--job-max-watchers", limits_.job_max_watchers, job_now));
  }
  ++per_tenant_[tenant];
  ++per_job_[job_id];
  return std::unique_ptr<Ticket>(new Ticket(this, tenant, job_id));
}

void WatcherGate::Leave(const Ticket& ticket) {
  std::lock_guard<std::mutex> lock(mu_);
  Decrement(&per_tenant_, ticket.tenant_);
  Decrement(&per_job_, ticket.job_id_);
}

}  // namespace mg::server
