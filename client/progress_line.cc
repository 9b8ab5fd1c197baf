#include "client/progress_line.h"

#include <algorithm>
#include <cstdio>
#include <limits>

#include "client/display_width.h"
#include "client/job_format.h"
#include "client/terminal.h"

namespace mg::client {

namespace {

constexpr int kMinBar = 10, kMaxBar = 40;

// A part of the line after the bar; `drop` orders what goes first when the
// line is too wide (lower first); the step count is kept.
struct Part {
  std::string text;
  int drop;
};
constexpr int kKeep = std::numeric_limits<int>::max();
constexpr int kDropStart = 100, kDropEta = 101, kDropStage = 102;

std::string Join(const std::vector<Part>& parts) {
  std::string out;
  for (const Part& p : parts) out += (out.empty() ? "" : " ") + p.text;
  return out;
}

}  // namespace

std::string StepCount(const pb::JobEvent& e) {
  std::string count = std::to_string(e.iteration());
  if (e.budget() > 0) count += "/" + std::to_string(e.budget());
  return count;
}

std::vector<std::string> LossTerms(const pb::JobEvent& e) {
  std::vector<std::string> terms;
  for (const char* term : {"total", "mse", "vgg"}) {
    auto it = e.losses().find(term);
    if (it == e.losses().end()) continue;
    char buf[48];
    std::snprintf(buf, sizeof(buf), "%s=%.4g", term, it->second);
    terms.push_back(buf);
  }
  return terms;
}

std::string ProgressLine(const pb::JobEvent& e, int columns, bool colour) {
  const int width = std::max(columns - 1, 1);
  std::vector<Part> parts;
  if (!e.stage().empty()) parts.push_back({e.stage(), kDropStage});
  if (!e.start().empty()) parts.push_back({e.start(), kDropStart});
  parts.push_back({StepCount(e), kKeep});
  const std::vector<std::string> losses = LossTerms(e);
  for (size_t i = 0; i < losses.size(); ++i)  // the last term first
    parts.push_back({losses[i], static_cast<int>(losses.size() - i)});
  if (e.eta_seconds() > 0)
    parts.push_back({"eta " + FormatDuration(e.eta_seconds()), kDropEta});

  // "[" bar "] " around the bar.
  auto bar_room = [&] {
    return width - 3 - static_cast<int>(DisplayWidth(Join(parts)));
  };
  while (bar_room() < kMinBar) {
    auto first = std::min_element(
        parts.begin(), parts.end(),
        [](const Part& a, const Part& b) { return a.drop < b.drop; });
    if (first->drop == kKeep) break;
    parts.erase(first);
  }
  const std::string info = Join(parts);
  const int bar = std::min(bar_room(), kMaxBar);
  if (bar < kMinBar) return ClipToWidth(info, static_cast<size_t>(width));
  const double done =
      e.budget() > 0
          ? std::min(1.0, static_cast<double>(e.iteration()) / e.budget())
          : 0;
  const int filled = static_cast<int>(done * bar);
  return "[" + Coloured(std::string(filled, '#'), kGreen, colour) +
         std::string(bar - filled, '.') + "] " + info;
}

}  // namespace mg::client
