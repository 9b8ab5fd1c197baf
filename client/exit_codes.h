// mgclient's exit codes: scripts can rely on these (also in --help).
#pragma once

#include <grpcpp/support/status.h>

namespace mg::client {

enum ExitCode {
  kExitOk = 0,            // accepted / done (under --watch: SUCCEEDED)
  kExitError = 1,         // anything else (local I/O, unexpected reply)
  kExitUsage = 2,         // bad command line or unreadable input files
  kExitUnavailable = 3,   // server unreachable, shutting down, timed out
  kExitRejected = 4,      // INVALID_ARGUMENT / FAILED_PRECONDITION ...
  kExitAuth = 5,          // UNAUTHENTICATED / PERMISSION_DENIED
  kExitNotFound = 6,      // no such job
  kExitExhausted = 7,     // RESOURCE_EXHAUSTED: queue full, quota, limits
  kExitJobFailed = 8,     // the job ended FAILED
  kExitJobCancelled = 9,  // the job ended CANCELLED
};

constexpr const char* kExitCodeHelp =
    "Exit codes: 0 ok (with --watch: job SUCCEEDED), 1 other error, 2 usage, "
    "3 server unavailable, 4 request rejected (bad input), 5 not "
    "authenticated / not permitted, 6 job not found, 7 resource exhausted "
    "(queue full, quota, upload limit), 8 job FAILED, 9 job CANCELLED.";

inline int ExitCodeFor(const grpc::Status& s) {
  switch (s.error_code()) {
    case grpc::StatusCode::OK:
      return kExitOk;
    case grpc::StatusCode::UNAVAILABLE:
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return kExitUnavailable;
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::FAILED_PRECONDITION:
    case grpc::StatusCode::OUT_OF_RANGE:
    case grpc::StatusCode::ALREADY_EXISTS:
      return kExitRejected;
    case grpc::StatusCode::UNAUTHENTICATED:
    case grpc::StatusCode::PERMISSION_DENIED:
      return kExitAuth;
    case grpc::StatusCode::NOT_FOUND:
      return kExitNotFound;
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return kExitExhausted;
    default:
      return kExitError;
  }
}

}  // namespace mg::client
