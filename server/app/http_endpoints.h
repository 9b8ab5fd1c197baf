// The HTTP side port: GET /metrics (Prometheus text 0.0.4), /healthz (the
// process is up) and /readyz (200 while ready, else 503 and why:
// server/app/readiness.h).
#pragma once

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
  // `unready`: why the server is not ready, empty when it is.
  HttpEndpoints(std::function<std::string()> metrics,
                std::function<std::string()> unready);
  ~HttpEndpoints();
  // Binds HOST:PORT and serves on a thread.
  Status Start(const std::string& listen);
  void Stop();

 private:
  std::function<std::string()> metrics_;
  std::function<std::string()> unready_;
  std::unique_ptr<httplib::Server> http_;
  std::thread thread_;
};

}  // namespace mg::server
