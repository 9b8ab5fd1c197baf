// The machine-readable part of a refusal: the google.rpc.Status a server
// sends in grpc-status-details-bin (docs/api.md, "Errors").
#pragma once

#include <grpcpp/support/status.h>

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace mg::client {

struct ErrorDetails {
  std::string reason;  // ErrorInfo.reason; empty: the status had no details
  std::string domain;
  std::map<std::string, std::string> metadata;
  std::optional<double> retry_delay_s;  // RetryInfo: retrying may succeed
  // BadRequest: (field, description) for each wrong request field.
  std::vector<std::pair<std::string, std::string>> field_violations;
};

// What `status`'s binary error details say; all empty for a status without
// them (a transport failure, a server older than the details) or with
// details that do not parse.
ErrorDetails ErrorDetailsOf(const grpc::Status& status);

}  // namespace mg::client
