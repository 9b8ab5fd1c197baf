// Machine-readable causes of refusals. Every non-OK status the API returns
// names one reason of AllReasons() (docs/api.md lists them): a status made
// with Refusal, WithReason or FieldError carries its reason, metadata and
// field violations inside it, through MG_RETURN_IF_ERROR and WithContext;
// ToGrpc (server/api/grpc_status.h) turns them into google.rpc details. A
// status made without one gets its code's reason.
//
// mg::Status (core/engine/status.h) has no payload, and giving it one would
// rebuild every engine file, so the detail rides at the end of the message
// behind a per-process random mark that client text cannot forge.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/engine/status.h"

namespace mg::server {

enum class Reason {
  // The reason of a status made without one: its code's name.
  kCancelled,
  kUnknown,
  kInvalidArgument,
  kDeadlineExceeded,
  kNotFound,
  kAlreadyExists,
  kPermissionDenied,
  kResourceExhausted,
  kFailedPrecondition,
  kAborted,
  kOutOfRange,
  kUnimplemented,
  kInternal,
  kUnavailable,
  kDataLoss,
  kUnauthenticated,
  // Specific causes.
  kQueueFull,
  kTenantQuota,
  kTenantStorageQuota,
  kUploadsBusy,
  kTenantUploadsBusy,
  kStagingFull,
  kTooManyImages,
  kUploadTooLarge,
  kFileTooLarge,
  kPixelsTooMany,
  kJobMemory,
  kOptionOverLimit,
  kInvalidCapture,
  kModelMissing,
  kJobNotSucceeded,
  kResultsMissing,
  kShuttingDown,
  kMalformedJobId,
  kTenantStagingFull,
  kWatchersBusy,
  kTenantWatchersBusy,
  kDecodesBusy,
};

struct ReasonInfo {
  Reason reason;
  const char* name;   // ErrorInfo.reason
  StatusCode code;    // the code a Refusal of this reason has
  int retry_after_s;  // RetryInfo delay; 0: not worth retrying unchanged
};

// Every reason, in enum order.
const std::vector<ReasonInfo>& AllReasons();
const ReasonInfo& InfoOf(Reason reason);

using ErrorMetadata = std::vector<std::pair<std::string, std::string>>;

struct FieldViolation {
  std::string field;        // "options.iterations", "files[].name", ...
  std::string description;  // empty: the status's message says it
};

struct ErrorDetail {
  Reason reason = Reason::kUnknown;
  ErrorMetadata metadata;
  std::vector<FieldViolation> violations;
};

// A status of `reason`'s code: `message` for people, the rest for machines.
Status Refusal(Reason reason, std::string message, ErrorMetadata metadata = {});
// `status` (its code and message) with `reason` attached; OK stays OK.
Status WithReason(const Status& status, Reason reason,
                  ErrorMetadata metadata = {});
// INVALID_ARGUMENT for the request field `field`; `message` names it too.
Status FieldError(std::string field, std::string message);

// The metadata of a refusal by a server limit: the flag that sets it, its
// value and the value that broke it.
ErrorMetadata LimitMetadata(const std::string& flag, int64_t limit,
                            int64_t value);

// The message without the attached detail.
std::string HumanMessage(const Status& status);
// The attached detail, or the reason of the status's code.
ErrorDetail DetailOf(const Status& status);

}  // namespace mg::server
