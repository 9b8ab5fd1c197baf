#include "server/app/http_endpoints.h"

#include <httplib.h>

#include "core/engine/catch_all.h"

namespace mg::server {

HttpEndpoints::HttpEndpoints(std::function<std::string()> metrics,
                             std::function<std::string()> unready)
    : metrics_(std::move(metrics)),
      unready_(std::move(unready)),
      http_(std::make_unique<httplib::Server>()) {}

HttpEndpoints::~HttpEndpoints() { Stop(); }

Status HttpEndpoints::Start(const std::string& listen) {
  size_t colon = listen.rfind(':');
  if (colon == std::string::npos) {
    return InvalidArgumentError(
        "--metrics-listen must be HOST:PORT or off, "
        "got " +
        listen);
  }
  std::string host = listen.substr(0, colon);
  if (host.size() > 2 && host.front() == '[') {
    host = host.substr(1, host.size() - 2);
  }
  int port = 0;
  try {
    port = std::stoi(listen.substr(colon + 1));
  } catch (const std::exception&) {
    return InvalidArgumentError("--metrics-listen port is not a number: " +
                                listen);
  }
  // The HTTP handlers' wall: a throwing handler answers 500 with the
  // message instead of ending the process.
  http_->set_exception_handler([](const httplib::Request&,
                                  httplib::Response& res,
                                  std::exception_ptr caught) {
    res.status = 500;
    res.set_content(StatusFromException("http", caught).ToString() + "\n",
                    "text/plain");
  });
  http_->Get(
      "/metrics", [this](const httplib::Request&, httplib::Response& res) {
        res.set_content(metrics_(), "text/plain; version=0.0.4; charset=utf-8");
      });
  http_->Get("/healthz", [](const httplib::Request&, httplib::Response& res) {
    res.set_content("ok\n", "text/plain");
  });
  http_->Get(
      "/readyz", [this](const httplib::Request&, httplib::Response& res) {
        const std::string why = unready_();
        res.status = why.empty() ? 200 : 503;
        res.set_content(why.empty() ? "ready\n" : "not ready: " + why + "\n",
                        "text/plain");
      });
  // httplib's default is SO_REUSEPORT, which lets a second server share a
  // taken port (and answer for this one); SO_REUSEADDR only allows a restart
  // over connections in TIME_WAIT.
  http_->set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  });
  if (!http_->bind_to_port(host.c_str(), port)) {
    return Status(StatusCode::kUnavailable,
                  "cannot listen for HTTP on " + listen);
  }
  thread_ = std::thread([this] { http_->listen_after_bind(); });
  return OkStatus();
}

void HttpEndpoints::Stop() {
  if (thread_.joinable()) {
    http_->stop();
    thread_.join();
  }
}

}  // namespace mg::server
