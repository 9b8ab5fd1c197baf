// mg::Status -> grpc::Status: the codes share their numbering, and every
// non-OK status leaves with a google.rpc.Status in its binary error details
// (grpc-status-details-bin) holding an ErrorInfo with its reason
// (server/util/error_reason.h), a RetryInfo when retrying helps and a
// BadRequest when request fields were wrong.
#pragma once

#include <grpcpp/support/status.h>

#include "core/engine/status.h"

namespace mg::server {

// ErrorInfo.domain of every reason.
inline constexpr char kErrorDomain[] = "mgserve.materialgan.v1";

grpc::Status ToGrpc(const Status& s);

}  // namespace mg::server
