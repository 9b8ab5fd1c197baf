#include "client/job_format.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "client/display_width.h"

namespace mg::client {

namespace {

using nlohmann::json;

std::string Printf(const char* format, double value) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, value);
  return buf;
}

// "0.00123", "12.5": four significant digits read well for losses.
std::string Number(double v) { return Printf("%.4g", v); }

std::string Join(const std::vector<std::string>& parts, const char* sep) {
  std::string out;
  for (const std::string& p : parts) out += (out.empty() ? "" : sep) + p;
  return out;
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), ::tolower);
  return s;
}

std::string StateName(pb::JobState s) { return pb::JobState_Name(s); }

std::string MethodName(const pb::Job& job) {
  return job.options().method() == pb::PERPIXEL ? "perpixel" : "materialgan";
}

std::string ErrorCodeName(pb::JobErrorCode code) {
  std::string name = pb::JobErrorCode_Name(code);
  const std::string prefix = "JOB_ERROR_";
  if (name.rfind(prefix, 0) == 0) name = name.substr(prefix.size());
  return Lower(name);
}

std::string Timestamp(int64_t unix_ms) {
  std::time_t t = static_cast<std::time_t>(unix_ms / 1000);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%d %H:%M:%S UTC", &tm);
  return buf;
}

// A longer label is cut in the job table.
constexpr size_t kLabelColumns = 24;

// Values of a job block start in this column; a result block's, indented
// by two, one column further.
constexpr size_t kJobValueColumn = 13, kResultKeyWidth = 12;

// "label:   value" with the values of a block aligned: the key padded to
// `width` columns (at least one space).
void Line(std::ostringstream& o, const std::string& indent,
          const std::string& label, const std::string& value,
          size_t width = kJobValueColumn) {
  std::string key = label + ":";
  o << indent << key
    << std::string(key.size() < width ? width - key.size() : 1, ' ') << value
    << "\n";
}

}  // namespace

std::string FormatDuration(double seconds) {
  if (!(seconds >= 0)) return "?";
  if (seconds < 60) return Printf("%.1f s", seconds);
  long s = static_cast<long>(seconds + 0.5);
  char buf[32];
  if (s < 3600) {
    std::snprintf(buf, sizeof(buf), "%ldm %lds", s / 60, s % 60);
  } else {
    std::snprintf(buf, sizeof(buf), "%ldh %ldm", s / 3600, (s / 60) % 60);
  }
  return buf;
}

std::string FormatAgo(int64_t then_ms, int64_t now_ms) {
  if (then_ms <= 0) return "-";
  const int64_t s = std::max<int64_t>(0, (now_ms - then_ms) / 1000);
  auto ago = [](int64_t n, const char* unit) {
    return std::to_string(n) + " " + unit + " ago";
  };
  if (s < 5) return "just now";
  if (s < 60) return ago(s, "s");
  if (s < 3600) return ago(s / 60, "min");
  if (s < 86400) return ago(s / 3600, "h");
  return ago(s / 86400, "d");
}

double JobDurationSeconds(const pb::Job& job, int64_t now_ms) {
  if (job.started_unix_ms() <= 0) return -1;
  const int64_t end =
      job.finished_unix_ms() > 0 ? job.finished_unix_ms() : now_ms;
  return std::max<int64_t>(0, end - job.started_unix_ms()) / 1000.0;
}

std::string FormatProgress(const pb::Job& job) {
  if (job.state() != pb::RUNNING || job.progress().stage().empty()) return "";
  const pb::JobProgress& p = job.progress();
  std::string out = p.stage();
  if (p.budget() > 0) {
    out +=
        " " + std::to_string(p.iteration()) + "/" + std::to_string(p.budget());
  }
  return out;
}

std::string FormatResult(const std::string& summary_json) {
  json s = json::parse(summary_json, nullptr, /*allow_exceptions=*/false);
  if (!s.is_object()) return "result: (summary is not readable JSON)\n";
  auto str = [&](const char* key) {
    return s.contains(key) && s[key].is_string() ? s[key].get<std::string>()
                                                 : std::string();
  };
  auto num = [&](const json& j, const char* key, double* out) {
    if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return false;
    *out = j[key].get<double>();
    return true;
  };
  std::ostringstream o;
  auto field = [&o](const std::string& label, const std::string& value) {
    Line(o, "  ", label, value, kResultKeyWidth);
  };
  o << "result:\n";
  std::string method = str("method");
  if (!str("start").empty()) method += " (start: " + str("start") + ")";
  if (!method.empty()) field("method", method);
  double v = 0;
  if (num(s, "iterations", &v)) {
    std::string steps = Printf("%.0f", v);
    double trials = 0;
    if (num(s, "trial_iterations", &trials) && trials > 0) {
      steps += Printf(" (+%.0f trial steps)", trials);
    }
    field("steps", steps);
  }
  if (s.contains("losses") && s["losses"].is_object()) {
    std::vector<std::string> parts;
    for (const char* term : {"mse", "vgg", "total"}) {
      if (num(s["losses"], term, &v) &&
          (std::string(term) == "mse" || v != 0)) {
        parts.push_back(std::string(term) + " " + Number(v));
      }
    }
    if (!parts.empty()) field("final loss", Join(parts, "  "));
  }
  if (num(s, "heldout_rmse", &v)) {
    double views = 0;
    num(s, "heldout_views", &views);
    field("held-out", "rmse " + Number(v) + Printf(" on %.0f view", views) +
                          (views == 1 ? "" : "s"));
  }
  if (s.contains("resolutions") && s["resolutions"].is_array()) {
    std::vector<std::string> res;
    for (const json& r : s["resolutions"]) {
      if (!r.is_number()) continue;
      std::string name = std::to_string(r.get<int>());
      if (res.empty() || res.back() != name) res.push_back(name);
    }
    if (!res.empty()) field("resolution", Join(res, " -> "));
  }
  if (num(s, "seconds", &v)) field("time", FormatDuration(v));
  if (s.contains("files") && s["files"].is_array()) {
    std::vector<std::string> files;
    for (const json& f : s["files"])
      if (f.is_string()) files.push_back(f.get<std::string>());
    if (!files.empty()) field("files", Join(files, " "));
  }
  if (!str("note").empty()) field("note", str("note"));
  if (num(s, "nonfinite_events", &v) && v > 0) {
    o << "warning: " << Printf("%.0f", v)
      << " non-finite step(s) recovered (rolled back, smaller step)\n";
  }
  if (s.contains("warnings") && s["warnings"].is_array()) {
    for (const json& w : s["warnings"])
      if (w.is_string()) o << "warning: " << w.get<std::string>() << "\n";
  }
  return o.str();
}

std::string DescribeJob(const pb::Job& job, int64_t now_ms) {
  std::ostringstream o;
  const std::string in;
  Line(o, in, "id", job.id());
  Line(o, in, "state",
       StateName(job.state()) +
           (job.from_cache() ? " (answered from cache)" : ""));
  Line(o, in, "method", MethodName(job));
  if (!job.label().empty()) Line(o, in, "label", job.label());
  Line(o, in, "images",
       std::to_string(job.num_images()) + (job.raw_photos() ? " (raw)" : ""));
  if (job.created_unix_ms() > 0) {
    Line(o, in, "created",
         Timestamp(job.created_unix_ms()) + " (" +
             FormatAgo(job.created_unix_ms(), now_ms) + ")");
  }
  if (job.started_unix_ms() > 0)
    Line(o, in, "started", Timestamp(job.started_unix_ms()));
  if (job.finished_unix_ms() > 0)
    Line(o, in, "finished", Timestamp(job.finished_unix_ms()));
  const double duration = JobDurationSeconds(job, now_ms);
  if (duration >= 0) {
    Line(o, in, "duration",
         FormatDuration(duration) +
             (job.finished_unix_ms() > 0 ? "" : " so far"));
  }
  if (job.attempts() > 1)
    Line(o, in, "attempts", std::to_string(job.attempts()));
  if (job.state() == pb::QUEUED) {
    Line(o, in, "queue",
         job.queue_position() == 0
             ? std::string("next to run")
             : std::to_string(job.queue_position()) + " job(s) ahead");
  }
  if (job.state() == pb::RUNNING && !FormatProgress(job).empty())
    Line(o, in, "progress", FormatProgress(job));
  if ((job.state() == pb::QUEUED || job.state() == pb::RUNNING) &&
      job.eta_seconds() > 0) {
    Line(o, in, "eta", FormatDuration(job.eta_seconds()));
  }
  if (!job.error().empty()) {
    std::string code = job.error_code() == pb::JOB_ERROR_UNSPECIFIED
                           ? ""
                           : " [" + ErrorCodeName(job.error_code()) + "]";
    Line(o, in, "error", job.error() + code);
  }
  if (job.state() == pb::SUCCEEDED && !job.summary_json().empty())
    o << FormatResult(job.summary_json());
  return o.str();
}

std::string FormatJobTable(const std::vector<pb::Job>& jobs, int64_t now_ms) {
  const std::vector<std::string> header = {"ID",       "STATE",   "METHOD",
                                           "LABEL",    "CREATED", "DURATION",
                                           "PROGRESS", "ETA"};
  std::vector<std::vector<std::string>> rows = {header};
  for (const pb::Job& job : jobs) {
    const double duration = JobDurationSeconds(job, now_ms);
    const bool pending =
        job.state() == pb::QUEUED || job.state() == pb::RUNNING;
    rows.push_back(
        {job.id(), StateName(job.state()), MethodName(job),
         job.label().empty() ? "-" : ClipToWidth(job.label(), kLabelColumns),
         FormatAgo(job.created_unix_ms(), now_ms),
         duration >= 0 ? FormatDuration(duration) : "-",
         job.state() == pb::QUEUED
             ? "queued #" + std::to_string(job.queue_position() + 1)
             : (FormatProgress(job).empty() ? "-" : FormatProgress(job)),
         pending && job.eta_seconds() > 0 ? FormatDuration(job.eta_seconds())
                                          : "-"});
  }
  std::vector<size_t> width(header.size(), 0);
  for (const auto& row : rows)
    for (size_t c = 0; c < row.size(); ++c)
      width[c] = std::max(width[c], DisplayWidth(row[c]));
  std::ostringstream o;
  for (const auto& row : rows) {
    std::string line;
    for (size_t c = 0; c < row.size(); ++c) {
      line += row[c];
      if (c + 1 < row.size())
        line += std::string(width[c] - DisplayWidth(row[c]) + 2, ' ');
    }
    o << line << "\n";
  }
  return o.str();
}

int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace mg::client
