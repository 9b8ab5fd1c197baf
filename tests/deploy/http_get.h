// A minimal blocking HTTP/1.0 GET against 127.0.0.1, enough to read the
// server's /metrics, /healthz and /readyz in tests without another library.
#pragma once

#include <string>

namespace mg::deploy_test {

struct HttpResponse {
  int status = 0;  // 0 when no response (connection refused, timeout)
  std::string body;
};

HttpResponse HttpGet(int port, const std::string& path);

// A TCP port on 127.0.0.1 that was free a moment ago (bound, then closed).
int FreePort();

}  // namespace mg::deploy_test
