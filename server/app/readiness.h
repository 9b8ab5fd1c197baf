// Readiness that tells the truth: the server is ready while its job store
// answers and no running job has gone without a progress event for longer
// than --readiness-stall-seconds. /readyz and the gRPC health status of the
// API service follow it (server_app.cc); liveness (/healthz, the health
// status of service "") stays "the process is up".
#pragma once

#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

#include "core/engine/status.h"

namespace mg::server {

class Readiness {
 public:
  struct Probes {
    std::function<Status()> store;  // a trivial query
    // Seconds since the quietest running job's last progress event; 0 when
    // nothing runs.
    std::function<double()> seconds_since_progress;
  };
  // `on_change(reason)` runs on the monitor's thread at each change; an
  // empty reason means ready.
  using OnChange = std::function<void(const std::string& reason)>;

  // Probes every `period_seconds` on a thread of its own; period 0 starts
  // no thread (a test calls Check).
  Readiness(Probes probes, double stall_seconds, double period_seconds,
            OnChange on_change);
  ~Readiness() { Stop(); }
  // Stops the monitor: no more on_change calls once it returns.
  void Stop();
  Readiness(const Readiness&) = delete;
  Readiness& operator=(const Readiness&) = delete;

  // Probes once now.
  void Check();
  // Why the server is not ready; empty when it is.
  std::string reason() const;

 private:
  enum class Verdict { kReady, kStoreDown, kStalled };
  struct Finding {
    Verdict verdict = Verdict::kReady;
    std::string reason;
  };
  void Loop();
  Finding Probe() const;

  const Probes probes_;
  const double stall_seconds_, period_seconds_;
  const OnChange on_change_;
  mutable std::mutex mu_;
  std::condition_variable stop_cv_;
  bool stopping_ = false;
  Finding now_;  // the server starts ready once it serves
  std::thread thread_;
};

}  // namespace mg::server
