// How mgclient prints: JSON lines for scripts, a progress bar on a
// terminal, plain lines otherwise.
#pragma once

#include <chrono>
#include <string>

#include "materialgan/v1/materialgan.pb.h"

namespace mg::client {

namespace pb = ::materialgan::v1;

// One-line JSON with proto field names and enum names ("state":"QUEUED").
std::string ToJsonLine(const google::protobuf::Message& message);

// Renders watch events: JSON lines on stdout with --json; otherwise a
// redrawn bar on a terminal (stderr) or throttled plain lines (stdout), and the
// final summary as a result block (job_format.h) on stdout.
class EventPrinter {
 public:
  // `quiet`: no progress at all, only states, warnings and the result.
  EventPrinter(bool json, bool tty, bool quiet = false)
      : json_(json), tty_(tty), quiet_(quiet) {}
  void Print(const pb::JobEvent& event);
  void Finish();  // ends the bar's line

 private:
  bool json_, tty_, quiet_;
  bool bar_open_ = false;
  std::chrono::steady_clock::time_point last_plain_{};
};

}  // namespace mg::client
