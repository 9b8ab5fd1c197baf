// spdlog set-up: human-readable lines, or one JSON object per line. The
// context of a line (job, tenant, method, RPC, status code) is a set of
// fields, not words in the message: JSON keys with --log-json, key=value
// before the message otherwise.
#pragma once

#include <spdlog/spdlog.h>

#include <string>

namespace mg::server {

void SetupLogging(bool json);

struct LogFields {
  std::string job_id;
  std::string tenant;
  std::string method;  // the job's method: materialgan | perpixel
  std::string rpc;     // the gRPC method: SubmitJob, ...
  std::string code;    // a status code name: INVALID_ARGUMENT, ...
};

// Adds the non-empty `fields` to every line this thread logs until the
// scope ends (spdlog formats on the calling thread); scopes nest.
class ScopedLogFields {
 public:
  explicit ScopedLogFields(const LogFields& fields);
  ~ScopedLogFields();
  ScopedLogFields(const ScopedLogFields&) = delete;
  ScopedLogFields& operator=(const ScopedLogFields&) = delete;

 private:
  LogFields saved_;
};

// The fields the next line of this thread carries.
const LogFields& CurrentLogFields();

// One line about job `job_id`: the id becomes the job_id field.
template <typename... Args>
void LogJob(spdlog::level::level_enum level, const std::string& job_id,
            spdlog::format_string_t<Args...> format, Args&&... args) {
  LogFields fields;
  fields.job_id = job_id;
  ScopedLogFields scope(fields);
  spdlog::log(level, format, std::forward<Args>(args)...);
}

}  // namespace mg::server
