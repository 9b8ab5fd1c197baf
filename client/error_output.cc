#include "client/error_output.h"

#include <iostream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "client/error_details.h"
#include "client/exit_codes.h"

namespace mg::client {

const char* StatusCodeName(grpc::StatusCode code) {
  static const char* const kNames[] = {"OK",
                                       "CANCELLED",
                                       "UNKNOWN",
                                       "INVALID_ARGUMENT",
                                       "DEADLINE_EXCEEDED",
                                       "NOT_FOUND",
                                       "ALREADY_EXISTS",
                                       "PERMISSION_DENIED",
                                       "RESOURCE_EXHAUSTED",
                                       "FAILED_PRECONDITION",
                                       "ABORTED",
                                       "OUT_OF_RANGE",
                                       "UNIMPLEMENTED",
                                       "INTERNAL",
                                       "UNAVAILABLE",
                                       "DATA_LOSS",
                                       "UNAUTHENTICATED"};
  const int i = static_cast<int>(code);
  return i >= 0 && i < static_cast<int>(std::size(kNames)) ? kNames[i]
                                                           : "UNKNOWN";
}

ClientError ErrorOf(const grpc::Status& status) {
  return {StatusCodeName(status.error_code()), ErrorDetailsOf(status).reason,
          status.error_message()};
}

ClientError LocalError(grpc::StatusCode code, const std::string& message) {
  return {StatusCodeName(code), "", message};
}

std::string ErrorJson(const ClientError& error) {
  const nlohmann::json object = {{"error",
                                  {{"code", error.code},
                                   {"reason", error.reason},
                                   {"message", error.message}}}};
  // Invalid UTF-8 from a server becomes U+FFFD instead of an exception.
  return object.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string ErrorLine(const std::string& what, const ClientError& error) {
  std::string line = "mgclient: " + (what.empty() ? "" : what + ": ") +
                     error.message + " [" + error.code;
  if (!error.reason.empty() && error.reason != error.code)
    line += " " + error.reason;
  return line + "]";
}

void PrintError(const std::string& what, const ClientError& error, bool json) {
  if (json) {
    std::cout << ErrorJson(error) << std::endl;
  } else {
    std::cerr << ErrorLine(what, error) << std::endl;
  }
}

int FailedCall(const grpc::Status& status, const std::string& what, bool json) {
  PrintError(what, ErrorOf(status), json);
  return ExitCodeFor(status);
}

}  // namespace mg::client
