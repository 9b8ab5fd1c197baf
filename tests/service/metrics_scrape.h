// A server's /metrics as the tests read it.
#pragma once

#include <string>

namespace mg::testing {

// GET /metrics on the loopback `port`; empty when it does not answer 200.
std::string ScrapeMetrics(int port);

// The value of the sample `series`, written exactly as exposed (labels in
// name order); -1 when absent.
double MetricSample(const std::string& exposition, const std::string& series);

}  // namespace mg::testing
