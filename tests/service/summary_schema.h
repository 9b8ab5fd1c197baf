// The published result-summary schema (proto/materialgan/v1/
// job_summary.schema.json), checked against what the server really sends:
// the harness's channels record every summary a test receives (Job of a
// SUCCEEDED job, SUMMARY events), and each test process validates them all
// when it ends.
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>
#include <vector>

namespace mg::testing {

// Validates JSON documents against the schema (tests/fixtures/
// validate_json.py); "" when all conform, else one line per violation.
std::string SummarySchemaViolations(const std::vector<std::string>& summaries);

// An interceptor for a test's channels that records the summaries received.
std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>
SummaryRecorder();

// What the recorders saw so far in this process, each summary once.
std::vector<std::string> RecordedSummaries();

}  // namespace mg::testing
