// The HTTP side port: GET /metrics (Prometheus text 0.0.4), /healthz (the
// process is up) and /readyz (200 only while the gRPC service is serving).
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "core/engine/status.h"

namespace httplib {
class Server;
}

namespace mg::server {

class HttpEndpoints {
 public:
  HttpEndpoints(std::function<std::string()> metrics,
                const std::atomic<bool>* ready);
  ~HttpEndpoints();
  // Binds HOST:PORT and serves on a thread.
  Status Start(const std::string& listen);
  void Stop();

 private:
  std::function<std::string()> metrics_;
  const std::atomic<bool>* ready_;
  std::unique_ptr<httplib::Server> http_;
  std::thread thread_;
};

}  // namespace mg::server
