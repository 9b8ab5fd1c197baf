// How mgclient prints: JSON lines for scripts, a progress bar on a
// terminal, plain lines otherwise.
#pragma once

#include <chrono>
#include <string>

#include "client/terminal.h"
#include "materialgan/v1/materialgan.pb.h"

namespace mg::client {

namespace pb = ::materialgan::v1;

// One-line JSON with proto field names and enum names ("state":"QUEUED").
std::string ToJsonLine(const google::protobuf::Message& message);

// Renders watch events: JSON lines on stdout with --json; otherwise a bar
// redrawn on stderr when it is a terminal that can (terminal.h), or
// throttled plain lines on stdout, and the final summary as a result block
// (job_format.h) on stdout, wrapped to its width when it is a terminal.
class EventPrinter {
 public:
  // `quiet`: no progress at all, only states, warnings and the result.
  EventPrinter(bool json, bool quiet);
  void Print(const pb::JobEvent& event);
  void Finish();  // ends the bar's line

 private:
  bool json_, quiet_;
  TerminalStyle progress_;  // stderr's, when progress is shown there
  int result_columns_;      // stdout's width; 0: not a terminal
  bool bar_open_ = false;
  std::chrono::steady_clock::time_point last_plain_{};
};

}  // namespace mg::client
