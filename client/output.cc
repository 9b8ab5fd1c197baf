#include "client/output.h"

#include <google/protobuf/util/json_util.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "client/display_width.h"
#include "client/job_format.h"
#include "client/progress_line.h"

namespace mg::client {

std::string ToJsonLine(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  std::string out;
  if (!google::protobuf::util::MessageToJsonString(message, &out, options)
           .ok()) {
    return "{}";
  }
  return out;
}

namespace {

const char* StateColour(pb::JobState state) {
  switch (state) {
    case pb::SUCCEEDED:
      return kGreen;
    case pb::FAILED:
      return kRed;
    default:
      return kYellow;
  }
}

std::string Plain(const pb::JobEvent& e, bool colour) {
  std::ostringstream o;
  o << e.job_id() << " ";
  switch (e.kind()) {
    case pb::STATE:
      o << Coloured(
          pb::JobState_Name(e.state()), StateColour(e.state()),
          colour && e.state() != pb::RUNNING && e.state() != pb::QUEUED);
      if (!e.message().empty()) o << ": " << e.message();
      if (e.eta_seconds() > 0)
        o << " (eta " << FormatDuration(e.eta_seconds()) << ")";
      break;
    case pb::WARNING:
      o << Coloured("warning:", kYellow, colour) << " " << e.message();
      break;
    default:
      o << e.stage();
      if (!e.start().empty()) o << " " << e.start();
      if (e.resolution() > 0) o << " @" << e.resolution();
      if (e.iteration() > 0) o << " it " << StepCount(e);
      for (const std::string& term : LossTerms(e)) o << " " << term;
      if (e.eta_seconds() > 0) o << " eta " << FormatDuration(e.eta_seconds());
  }
  return o.str();
}

}  // namespace

EventPrinter::EventPrinter(bool json, bool quiet)
    : json_(json),
      quiet_(quiet),
      progress_(quiet ? TerminalStyle() : StyleOf(STDERR_FILENO)),
      result_columns_(
          StyleOf(STDOUT_FILENO).redraw ? TerminalColumns(STDOUT_FILENO) : 0) {}

void EventPrinter::Print(const pb::JobEvent& e) {
  if (json_) {
    std::cout << ToJsonLine(e) << std::endl;
    return;
  }
  if (quiet_ && e.kind() == pb::PROGRESS) return;
  bool step = e.kind() == pb::PROGRESS && e.iteration() > 0;
  // A step of a known budget redraws the bar; others (the final "done")
  // get a line of their own under it.
  if (progress_.redraw && step && e.budget() > 0) {
    std::cerr << "\r\033[K"
              << ProgressLine(e, TerminalColumns(STDERR_FILENO),
                              progress_.colour)
              << std::flush;
    bar_open_ = true;
    return;
  }
  if (step) {  // piped: at most one progress line a second, plus the last
    auto now = std::chrono::steady_clock::now();
    if (now - last_plain_ < std::chrono::seconds(1) &&
        e.iteration() != e.budget()) {
      return;
    }
    last_plain_ = now;
  }
  Finish();
  if (e.kind() == pb::SUMMARY) {  // the result, for the reader: stdout
    std::cout << WrapToWidth(FormatResult(e.summary_json()), result_columns_)
              << std::flush;
    return;
  }
  if (progress_.redraw) {
    std::cerr << WrapToWidth(Plain(e, progress_.colour),
                             TerminalColumns(STDERR_FILENO))
              << std::endl;
  } else {  // the progress lines are the output (a log, a pipe)
    std::cout << Plain(e, false) << std::endl;
  }
}

void EventPrinter::Finish() {
  if (bar_open_) {
    std::cerr << "\n";
    bar_open_ = false;
  }
}

}  // namespace mg::client
