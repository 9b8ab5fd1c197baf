#include "server/util/logging.h"

#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_color_sinks.h>

#include <memory>
#include <string_view>

#include "server/util/json_escape.h"

namespace mg::server {

namespace {

thread_local LogFields current_fields;

// What one line keeps of a message and of a field: a client's 4 MB id or
// label must not become a 4 MB log line.
constexpr size_t kMaxMessageBytes = 4096, kMaxFieldBytes = 256;

void Append(std::string_view text, spdlog::memory_buf_t& dest) {
  dest.append(text.data(), text.data() + text.size());
}

// `text`, at most `max_bytes` of it, escaped for JSON (json) or for one
// text line; a cut says how much it dropped.
std::string Escaped(std::string_view text, size_t max_bytes, bool json) {
  std::string out;
  const std::string_view kept = text.substr(0, max_bytes);
  if (json) {
    AppendJsonEscaped(kept, &out);
  } else {
    AppendTextEscaped(kept, &out);
  }
  if (kept.size() < text.size()) {
    out += "...[" + std::to_string(text.size() - kept.size()) + " bytes cut]";
  }
  return out;
}

// %* : the message, escaped for a JSON string (json) or for one line.
template <bool json>
class Message : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm&,
              spdlog::memory_buf_t& dest) override {
    Append(Escaped(std::string_view(msg.payload.data(), msg.payload.size()),
                   kMaxMessageBytes, json),
           dest);
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<Message>();
  }
};

template <typename Visit>
void ForEachField(const LogFields& f, Visit&& visit) {
  const std::pair<const char*, const std::string*> named[] = {
      {"job_id", &f.job_id},
      {"tenant", &f.tenant},
      {"method", &f.method},
      {"rpc", &f.rpc},
      {"code", &f.code}};
  for (const auto& [key, value] : named) {
    if (!value->empty()) visit(key, *value);
  }
}

// %& : the fields as JSON members, each after a comma.
class JsonFields : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg&, const std::tm&,
              spdlog::memory_buf_t& dest) override {
    ForEachField(current_fields, [&](const char* key, const std::string& v) {
      Append(",\"", dest);
      Append(key, dest);
      Append("\":\"", dest);
      Append(Escaped(v, kMaxFieldBytes, /*json=*/true), dest);
      Append("\"", dest);
    });
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<JsonFields>();
  }
};

// %& : the fields as key=value words, each followed by a space; values are
// escaped as in JSON so a client's text cannot start a fake log line.
class TextFields : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg&, const std::tm&,
              spdlog::memory_buf_t& dest) override {
    ForEachField(current_fields, [&](const char* key, const std::string& v) {
      Append(key, dest);
      Append("=", dest);
      Append(Escaped(v, kMaxFieldBytes, /*json=*/true), dest);
      Append(" ", dest);
    });
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<TextFields>();
  }
};

void Merge(const LogFields& from, LogFields* into) {
  for (auto [src, dst] : {std::pair{&from.job_id, &into->job_id},
                          {&from.tenant, &into->tenant},
                          {&from.method, &into->method},
                          {&from.rpc, &into->rpc},
                          {&from.code, &into->code}}) {
    if (!src->empty()) *dst = *src;
  }
}

}  // namespace

ScopedLogFields::ScopedLogFields(const LogFields& fields)
    : saved_(current_fields) {
  Merge(fields, &current_fields);
}

ScopedLogFields::~ScopedLogFields() { current_fields = saved_; }

const LogFields& CurrentLogFields() { return current_fields; }

void SetupLogging(bool json) {
  auto logger = spdlog::get("mgserver");
  if (!logger) logger = spdlog::stderr_color_mt("mgserver");
  spdlog::set_default_logger(logger);
  auto formatter = std::make_unique<spdlog::pattern_formatter>();
  if (json) {
    formatter->add_flag<Message<true>>('*').add_flag<JsonFields>('&').set_pattern(
        R"({"time":"%Y-%m-%dT%H:%M:%S.%e%z","level":"%l","thread":%t%&,"msg":"%*"})");
  } else {
    formatter->add_flag<Message<false>>('*')
        .add_flag<TextFields>('&')
        .set_pattern("%Y-%m-%d %H:%M:%S.%e %^%l%$ %&%*");
  }
  spdlog::set_formatter(std::move(formatter));
  spdlog::flush_on(spdlog::level::info);
}

}  // namespace mg::server
