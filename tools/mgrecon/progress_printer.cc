#include "tools/mgrecon/progress_printer.h"

#include <unistd.h>

#include <cstdio>

namespace mg {

namespace {
std::string Duration(double s) {
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof(buf), "%dh%02dm", int(s / 3600),
                  int(s / 60) % 60);
  else if (s >= 60)
    std::snprintf(buf, sizeof(buf), "%dm%02ds", int(s / 60), int(s) % 60);
  else
    std::snprintf(buf, sizeof(buf), "%.1fs", s);
  return buf;
}

double Loss(const ProgressEvent& e, const char* key) {
  auto it = e.losses.find(key);
  return it == e.losses.end() ? 0 : it->second;
}
}  // namespace

ProgressPrinter::ProgressPrinter(int every)
    : tty_(isatty(fileno(stderr))), every_(every) {}

void ProgressPrinter::OnProgress(const ProgressEvent& e) {
  if (e.kind == ProgressKind::kDone) {
    if (tty_) std::fputc('\n', stderr);
    return;
  }
  if (e.kind == ProgressKind::kStage) {
    std::fprintf(stderr, "%s%s: %s\n", tty_ ? "\r" : "", e.stage.c_str(),
                 e.message.c_str());
    return;
  }
  if (e.kind == ProgressKind::kWarning) {
    std::fprintf(stderr, "%swarning: %s (%s iteration %d)\n", tty_ ? "\n" : "",
                 e.message.c_str(), e.stage.c_str(), e.iteration);
    return;
  }
  const bool stage_end = e.iteration == e.budget;
  if (tty_) {
    const int width = 30;
    const int filled = e.budget > 0 ? width * e.iteration / e.budget : 0;
    std::string bar(filled, '#');
    bar.resize(width, '.');
    if (e.stage != last_stage_ && !last_stage_.empty())
      std::fputc('\n', stderr);
    std::fprintf(stderr,
                 "\r%-8s %-15s %4d [%s] %d/%d %-6s total %.5f mse %.5f "
                 "eta %s   ",
                 e.stage.c_str(), e.start.c_str(), e.resolution, bar.c_str(),
                 e.iteration, e.budget, e.phase.c_str(), Loss(e, "total"),
                 Loss(e, "mse"), Duration(e.eta_seconds).c_str());
  } else if (e.iteration % every_ == 0 || e.iteration == 1 || stage_end) {
    std::fprintf(stderr,
                 "stage=%s start=%s res=%d iteration=%d/%d phase=%s "
                 "total=%.6g mse=%.6g vgg=%.6g step=%.3fs eta=%s\n",
                 e.stage.c_str(), e.start.c_str(), e.resolution, e.iteration,
                 e.budget, e.phase.c_str(), Loss(e, "total"), Loss(e, "mse"),
                 Loss(e, "vgg"), e.step_seconds,
                 Duration(e.eta_seconds).c_str());
  }
  std::fflush(stderr);
  last_stage_ = e.stage;
}

}  // namespace mg
