// How mgclient reports an error: one line on stderr for a person, or with
// --json one object on stdout for a script:
//   {"error":{"code":"NOT_FOUND","reason":"JOB_NOT_FOUND","message":"..."}}
// `code` is the gRPC status name, `reason` the server's ErrorInfo reason
// (client/error_details.h; "" when it sent none, or for a local error).
#pragma once

#include <grpcpp/support/status.h>

#include <string>

namespace mg::client {

struct ClientError {
  std::string code;
  std::string reason;
  std::string message;
};

// "NOT_FOUND" for grpc::StatusCode::NOT_FOUND.
const char* StatusCodeName(grpc::StatusCode code);

ClientError ErrorOf(const grpc::Status& status);
// An error found before or without a call (flags, files): no reason.
ClientError LocalError(grpc::StatusCode code, const std::string& message);

// The JSON object above, on one line.
std::string ErrorJson(const ClientError& error);
// "mgclient: WHAT: MESSAGE [CODE REASON]"; without "WHAT: " when empty.
std::string ErrorLine(const std::string& what, const ClientError& error);

// ErrorJson on stdout with `json`, else ErrorLine on stderr.
void PrintError(const std::string& what, const ClientError& error, bool json);
// PrintError for a failed call; returns its exit code (exit_codes.h).
int FailedCall(const grpc::Status& status, const std::string& what, bool json);

}  // namespace mg::client
