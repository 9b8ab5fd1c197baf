// How many WatchJob streams are open at once, per tenant and per job: each
// holds a gRPC thread (server/app/connection_limits.h) and a copy of its
// job's history, so one tenant's watchers must leave room for the others'.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "core/engine/status.h"

namespace mg::server {

class WatcherGate {
 public:
  struct Limits {
    int tenant_max_watchers = 64;
    int job_max_watchers = 16;
  };

  // One open watcher; destroying it gives back its place.
  class Ticket {
   public:
    ~Ticket();
    Ticket(const Ticket&) = delete;
    Ticket& operator=(const Ticket&) = delete;

   private:
    friend class WatcherGate;
    Ticket(WatcherGate* gate, std::string tenant, std::string job_id)
        : gate_(gate), tenant_(std::move(tenant)), job_id_(std::move(job_id)) {}
    WatcherGate* gate_;
    std::string tenant_, job_id_;
  };

  explicit WatcherGate(const Limits& limits) : limits_(limits) {}

  // A place for a watcher of `tenant`'s job `job_id`; RESOURCE_EXHAUSTED
  // (TENANT_WATCHERS_BUSY or WATCHERS_BUSY) naming the limit when full.
  StatusOr<std::unique_ptr<Ticket>> Enter(const std::string& tenant,
                                          const std::string& job_id);

 private:
  void Leave(const Ticket& ticket);

  const Limits limits_;
  std::mutex mu_;
  std::map<std::string, int> per_tenant_, per_job_;
};

}  // namespace mg::server
