// Asserts a refusal's ErrorInfo reason: EXPECT_THAT(status,
// HasReason("QUEUE_FULL")) for a grpc::Status (its grpc-status-details-bin)
// or an mg::Status (the detail server/util/error_reason.h attaches);
// EXPECT_THAT(status, IsRefusal(grpc::StatusCode::NOT_FOUND, "NOT_FOUND")).
#pragma once

#include <gmock/gmock.h>
#include <grpcpp/support/status.h>

#include <string>

#include "client/error_details.h"
#include "core/engine/status.h"
#include "server/util/error_reason.h"

namespace mg::testing {

inline std::string ReasonOf(const grpc::Status& s) {
  return client::ErrorDetailsOf(s).reason;
}
inline std::string ReasonOf(const Status& s) {
  return server::InfoOf(server::DetailOf(s).reason).name;
}

MATCHER_P(HasReason, reason, "has ErrorInfo reason " + std::string(reason)) {
  const std::string got = ReasonOf(arg);
  *result_listener << "its reason is '" << got << "'";
  return got == reason;
}

// A grpc::Status with `code` and ErrorInfo reason `reason`.
MATCHER_P2(IsRefusal, code, reason,
           "is a refusal with reason " + std::string(reason)) {
  const std::string got = ReasonOf(arg);
  *result_listener << "code " << arg.error_code() << ", reason '" << got
                   << "': " << arg.error_message().substr(0, 200);
  return arg.error_code() == code && got == reason;
}

}  // namespace mg::testing
