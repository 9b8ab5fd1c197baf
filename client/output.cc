#include "client/output.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "client/job_format.h"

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

std::string Losses(const pb::JobEvent& e) {
  std::ostringstream o;
  for (const char* term : {"total", "mse", "vgg"}) {
    auto it = e.losses().find(term);
    if (it != e.losses().end()) {
      char buf[48];
      std::snprintf(buf, sizeof(buf), " %s=%.4g", term, it->second);
      o << buf;
    }
  }
  return o.str();
}

std::string Plain(const pb::JobEvent& e) {
  std::ostringstream o;
  o << e.job_id() << " ";
  switch (e.kind()) {
    case pb::STATE:
      o << pb::JobState_Name(e.state());
      if (!e.message().empty()) o << ": " << e.message();
      if (e.eta_seconds() > 0)
        o << " (eta " << FormatDuration(e.eta_seconds()) << ")";
      break;
    case pb::WARNING:
      o << "warning: " << e.message();
      break;
    default:
      o << e.stage();
      if (!e.start().empty()) o << " " << e.start();
      if (e.resolution() > 0) o << " @" << e.resolution();
      if (e.iteration() > 0) o << " it " << e.iteration() << "/" << e.budget();
      o << Losses(e);
      if (e.eta_seconds() > 0) o << " eta " << FormatDuration(e.eta_seconds());
  }
  return o.str();
}

}  // namespace

void EventPrinter::Print(const pb::JobEvent& e) {
  // Keeps proxies from cutting a quiet stream; nothing for the reader.
  if (e.kind() == pb::EVENT_KIND_HEARTBEAT) return;
  if (json_) {
    std::cout << ToJsonLine(e) << std::endl;
    return;
  }
  if (quiet_ && e.kind() == pb::PROGRESS) return;
  bool step = e.kind() == pb::PROGRESS && e.iteration() > 0;
  if (tty_ && step) {
    const int width = 30;
    double frac =
        e.budget() > 0
            ? std::min(1.0, static_cast<double>(e.iteration()) / e.budget())
            : 0;
    int filled = static_cast<int>(frac * width);
    std::cerr << "\r\033[K[" << std::string(filled, '#')
              << std::string(width - filled, '.') << "] " << e.stage() << " "
              << e.start() << " " << e.iteration() << "/" << e.budget()
              << Losses(e);
    if (e.eta_seconds() > 0)
      std::cerr << " eta " << FormatDuration(e.eta_seconds());
    std::cerr << std::flush;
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
    std::cout << FormatResult(e.summary_json()) << std::flush;
    return;
  }
  // Not a terminal: the progress lines are the output (a log, a pipe).
  (tty_ ? std::cerr : std::cout) << Plain(e) << std::endl;
}

void EventPrinter::Finish() {
  if (bar_open_) {
    std::cerr << "\n";
    bar_open_ = false;
  }
}

}  // namespace mg::client
