#include "client/transfer_progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

#include "client/display_width.h"
#include "client/terminal.h"

namespace mg::client {

namespace {

std::string Megabytes(int64_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.1f", bytes / 1e6);
  return buf;
}

// The meter's line cut to the terminal, whose last column would wrap.
std::string Fitted(const std::string& line) {
  return ClipToWidth(line, static_cast<size_t>(std::max(
                               TerminalColumns(STDERR_FILENO) - 1, 1)));
}

}  // namespace

bool ShowProgress(bool quiet) {
  return !quiet && StyleOf(STDERR_FILENO).redraw;
}

TransferProgress::TransferProgress(std::string verb, int64_t total_bytes,
                                   int total_files, bool enabled,
                                   std::ostream& out)
    : verb_(std::move(verb)),
      total_bytes_(total_bytes),
      total_files_(total_files),
      enabled_(enabled),
      out_(out) {}

std::string TransferProgress::Line(double seconds) const {
  std::string line = verb_ + " " + Megabytes(bytes_);
  if (total_bytes_ > 0) {
    line += "/" + Megabytes(total_bytes_) + " MB (" +
            std::to_string(bytes_ * 100 / total_bytes_) + "%)";
  } else {
    line += " MB";
  }
  line += ", " + std::to_string(files_);
  if (total_files_ > 0) line += "/" + std::to_string(total_files_);
  line += files_ == 1 && total_files_ <= 0 ? " file" : " files";
  if (seconds > 0) line += ", " + Megabytes(bytes_ / seconds) + " MB/s";
  return line;
}

void TransferProgress::Update(int64_t bytes, int files) {
  bytes_ = bytes;
  files_ = files;
  if (!enabled_) return;
  const Clock::time_point now = Clock::now();
  if (drawn_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  drawn_ = true;
  out_ << "\r\033[K"
       << Fitted(Line(std::chrono::duration<double>(now - start_).count()))
       << std::flush;
}

void TransferProgress::Finish() {
  if (!enabled_ || !drawn_) return;
  out_ << "\r\033[K"
       << Fitted(Line(
              std::chrono::duration<double>(Clock::now() - start_).count()))
       << "\n"
       << std::flush;
  drawn_ = false;
}

}  // namespace mg::client
