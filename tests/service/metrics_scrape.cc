#include "tests/service/metrics_scrape.h"

#include <httplib.h>

namespace mg::testing {

std::string ScrapeMetrics(int port) {
  httplib::Client http("127.0.0.1", port);
  auto res = http.Get("/metrics");
  return res && res->status == 200 ? res->body : std::string();
}

double MetricSample(const std::string& exposition, const std::string& series) {
  const std::string line = "\n" + series + " ";
  const size_t at = exposition.find(line);
  if (at == std::string::npos) return -1;
  return std::stod(exposition.substr(at + line.size()));
}

}  // namespace mg::testing
