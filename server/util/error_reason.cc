#include "server/util/error_reason.h"

#include <algorithm>
#include <cstdio>
#include <random>

namespace mg::server {

namespace {

using C = StatusCode;

// Seconds a client should wait before retrying a refusal of a full
// server: an upload slot frees within seconds, a queue place within a
// job's run.
constexpr int kRetryTransient = 1;
constexpr int kRetryUploadSlot = 5;
constexpr int kRetryQueuePlace = 30;
// A watcher leaves when its job ends or its client goes away.
constexpr int kRetryWatcherSlot = 5;

const std::vector<ReasonInfo> kReasons = {
    {Reason::kCancelled, "CANCELLED", C::kCancelled, 0},
    {Reason::kUnknown, "UNKNOWN", C::kUnknown, 0},
    {Reason::kInvalidArgument, "INVALID_ARGUMENT", C::kInvalidArgument, 0},
    {Reason::kDeadlineExceeded, "DEADLINE_EXCEEDED", C::kDeadlineExceeded,
     kRetryTransient},
    {Reason::kNotFound, "NOT_FOUND", C::kNotFound, 0},
    {Reason::kAlreadyExists, "ALREADY_EXISTS", C::kAlreadyExists, 0},
    {Reason::kPermissionDenied, "PERMISSION_DENIED", C::kPermissionDenied, 0},
    {Reason::kResourceExhausted, "RESOURCE_EXHAUSTED", C::kResourceExhausted,
     0},
    {Reason::kFailedPrecondition, "FAILED_PRECONDITION", C::kFailedPrecondition,
     0},
    {Reason::kAborted, "ABORTED", C::kAborted, kRetryTransient},
    {Reason::kOutOfRange, "OUT_OF_RANGE", C::kOutOfRange, 0},
    {Reason::kUnimplemented, "UNIMPLEMENTED", C::kUnimplemented, 0},
    {Reason::kInternal, "INTERNAL", C::kInternal, 0},
    {Reason::kUnavailable, "UNAVAILABLE", C::kUnavailable, kRetryTransient},
    {Reason::kDataLoss, "DATA_LOSS", C::kDataLoss, 0},
    {Reason::kUnauthenticated, "UNAUTHENTICATED", C::kUnauthenticated, 0},
    {Reason::kQueueFull, "QUEUE_FULL", C::kResourceExhausted, kRetryQueuePlace},
    {Reason::kTenantQuota, "TENANT_QUOTA", C::kResourceExhausted,
     kRetryQueuePlace},
    {Reason::kTenantStorageQuota, "TENANT_STORAGE_QUOTA", C::kResourceExhausted,
     0},
    {Reason::kUploadsBusy, "UPLOADS_BUSY", C::kResourceExhausted,
     kRetryUploadSlot},
    {Reason::kTenantUploadsBusy, "TENANT_UPLOADS_BUSY", C::kResourceExhausted,
     kRetryUploadSlot},
    {Reason::kStagingFull, "STAGING_FULL", C::kResourceExhausted,
     kRetryUploadSlot},
    {Reason::kTooManyImages, "TOO_MANY_IMAGES", C::kResourceExhausted, 0},
    {Reason::kUploadTooLarge, "UPLOAD_TOO_LARGE", C::kResourceExhausted, 0},
    {Reason::kFileTooLarge, "FILE_TOO_LARGE", C::kInvalidArgument, 0},
    {Reason::kPixelsTooMany, "PIXELS_TOO_MANY", C::kResourceExhausted, 0},
    {Reason::kJobMemory, "JOB_MEMORY", C::kResourceExhausted, 0},
    {Reason::kOptionOverLimit, "OPTION_OVER_LIMIT", C::kResourceExhausted, 0},
    {Reason::kInvalidCapture, "INVALID_CAPTURE", C::kInvalidArgument, 0},
    {Reason::kModelMissing, "MODEL_MISSING", C::kFailedPrecondition, 0},
    {Reason::kJobNotSucceeded, "JOB_NOT_SUCCEEDED", C::kFailedPrecondition, 0},
    {Reason::kResultsMissing, "RESULTS_MISSING", C::kDataLoss, 0},
    {Reason::kShuttingDown, "SHUTTING_DOWN", C::kUnavailable, kRetryTransient},
    {Reason::kMalformedJobId, "MALFORMED_JOB_ID", C::kInvalidArgument, 0},
    {Reason::kTenantStagingFull, "TENANT_STAGING_FULL", C::kResourceExhausted,
     kRetryUploadSlot},
    {Reason::kWatchersBusy, "WATCHERS_BUSY", C::kResourceExhausted,
     kRetryWatcherSlot},
    {Reason::kTenantWatchersBusy, "TENANT_WATCHERS_BUSY", C::kResourceExhausted,
     kRetryWatcherSlot},
    {Reason::kDecodesBusy, "DECODES_BUSY", C::kResourceExhausted,
     kRetryUploadSlot},
};

// Separates the detail's parts; stripped from values so they cannot split.
constexpr char kSeparator = '\x1f';
constexpr char kViolationTag = 'f', kMetadataTag = 'm';

// Starts the detail in a message: random per process, so a client's text
// quoted in a message never reads as one.
const std::string& Mark() {
  static const std::string mark = [] {
    std::random_device rd;
    char buf[40];
    std::snprintf(buf, sizeof(buf), "%c%08x%08x%c", kSeparator, rd(), rd(),
                  kSeparator);
    return std::string(buf);
  }();
  return mark;
}

std::string Clean(std::string s) {
  std::replace(s.begin(), s.end(), kSeparator, ' ');
  return s;
}

void AppendPart(std::string* out, char tag, const std::string& key,
                const std::string& value) {
  *out += kSeparator;
  *out += tag;
  *out += Clean(key) + "=" + Clean(value);
}

std::string Encode(const ErrorDetail& d) {
  std::string out = Mark() + InfoOf(d.reason).name;
  for (const auto& [key, value] : d.metadata) {
    AppendPart(&out, kMetadataTag, key, value);
  }
  for (const FieldViolation& v : d.violations) {
    AppendPart(&out, kViolationTag, v.field, v.description);
  }
  return out;
}

Reason ReasonNamed(const std::string& name, Reason fallback) {
  for (const ReasonInfo& info : kReasons) {
    if (name == info.name) return info.reason;
  }
  return fallback;
}

Reason ReasonOfCode(StatusCode code) {
  for (const ReasonInfo& info : kReasons) {
    if (info.code == code) return info.reason;  // the code's own comes first
  }
  return Reason::kUnknown;
}

Status Attach(StatusCode code, const std::string& message,
              const ErrorDetail& detail) {
  // A detail already attached is replaced, not nested.
  return Status(code, HumanMessage(Status(code, message)) + Encode(detail));
}

}  // namespace

const std::vector<ReasonInfo>& AllReasons() { return kReasons; }

const ReasonInfo& InfoOf(Reason reason) {
  return kReasons[static_cast<size_t>(reason)];
}

Status Refusal(Reason reason, std::string message, ErrorMetadata metadata) {
  return Attach(InfoOf(reason).code, message,
                {reason, std::move(metadata), {}});
}

Status WithReason(const Status& status, Reason reason, ErrorMetadata metadata) {
  if (status.ok()) return status;
  ErrorDetail detail = DetailOf(status);
  detail.reason = reason;
  detail.metadata.insert(detail.metadata.end(), metadata.begin(),
                         metadata.end());
  return Attach(status.code(), status.message(), detail);
}

Status FieldError(std::string field, std::string message) {
  ErrorDetail detail{Reason::kInvalidArgument, {}, {{std::move(field), ""}}};
  return Attach(StatusCode::kInvalidArgument, message, detail);
}

ErrorMetadata LimitMetadata(const std::string& flag, int64_t limit,
                            int64_t value) {
  return {{"limit", flag},
          {"limit_value", std::to_string(limit)},
          {"value", std::to_string(value)}};
}

std::string HumanMessage(const Status& status) {
  const std::string& m = status.message();
  return m.substr(0, m.find(Mark()));
}

ErrorDetail DetailOf(const Status& status) {
  ErrorDetail detail;
  detail.reason = ReasonOfCode(status.code());
  const std::string& m = status.message();
  const size_t at = m.find(Mark());
  if (at == std::string::npos) return detail;
  std::vector<std::string> parts;
  size_t begin = at + Mark().size();
  while (true) {
    const size_t end = m.find(kSeparator, begin);
    parts.push_back(m.substr(begin, end - begin));
    if (end == std::string::npos) break;
    begin = end + 1;
  }
  detail.reason = ReasonNamed(parts[0], detail.reason);
  for (size_t i = 1; i < parts.size(); ++i) {
    const std::string& p = parts[i];
    const size_t eq = p.find('=');
    if (p.empty() || eq == std::string::npos) continue;
    std::string key = p.substr(1, eq - 1), value = p.substr(eq + 1);
    if (p[0] == kMetadataTag) {
      detail.metadata.emplace_back(std::move(key), std::move(value));
    } else if (p[0] == kViolationTag) {
      detail.violations.push_back({std::move(key), std::move(value)});
    }
  }
  return detail;
}

}  // namespace mg::server
