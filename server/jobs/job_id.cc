#include "server/jobs/job_id.h"

#include <sys/random.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>

#include "server/util/error_reason.h"
#include "server/util/json_escape.h"

namespace mg::server {

namespace {

constexpr size_t kIdBytes = 16;                // 128 bits
constexpr size_t kLength = 2 * kIdBytes;       // hex digits of a new id
constexpr size_t kLegacyLength = 16;           // ids made before issue 25
constexpr size_t kQuotedPrefix = kLength + 8;  // what a refusal echoes

bool IsLowerHex(char c) {
  return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f');
}

void FillRandom(unsigned char* out, size_t n) {
  size_t got = 0;
  while (got < n) {
    const ssize_t r = getrandom(out + got, n - got, 0);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) {
      std::perror("mgserver: getrandom (job ids)");
      std::abort();
    }
    got += static_cast<size_t>(r);
  }
}

}  // namespace

std::string NewJobId() {
  unsigned char bytes[kIdBytes];
  FillRandom(bytes, sizeof(bytes));
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string id;
  id.reserve(kLength);
  for (unsigned char b : bytes) {
    id += kDigits[b >> 4];
    id += kDigits[b & 0xF];
  }
  return id;
}

Status CheckJobId(const std::string& id, const std::string& field) {
  bool ok = id.size() == kLength || id.size() == kLegacyLength;
  for (size_t i = 0; ok && i < id.size(); ++i) ok = IsLowerHex(id[i]);
  if (ok) return OkStatus();
  std::string quoted = JsonEscaped(id.substr(0, kQuotedPrefix));
  if (id.size() > kQuotedPrefix) quoted += "...";
  return WithReason(
      FieldError(field,
                 field + " \"" + quoted + "\" (" + std::to_string(id.size()) +
                     " bytes) is not a job id: job ids are " +
                     std::to_string(kLength) +
                     " (or, made before "
                     "this server version, " +
                     std::to_string(kLegacyLength) + ") lowercase hex digits"),
      Reason::kMalformedJobId, {{"field", field}});
}

}  // namespace mg::server
