// Upload and download progress on stderr: one redrawn line (bytes, rate,
// files) when stderr is a terminal and progress is wanted, nothing
// otherwise, so pipes and logs stay clean.
#pragma once

#include <chrono>
#include <cstdint>
#include <ostream>
#include <string>

namespace mg::client {

// Whether progress goes to stderr: a terminal that can redraw a line
// (terminal.h) and no --quiet.
bool ShowProgress(bool quiet);

class TransferProgress {
 public:
  // `total_bytes` / `total_files` <= 0: unknown (downloads). Writes to `out`
  // only when `enabled`.
  TransferProgress(std::string verb, int64_t total_bytes, int total_files,
                   bool enabled, std::ostream& out);
  // Redraws at most ten times a second.
  void Update(int64_t bytes, int files);
  // Draws the final state and ends the line (once it was drawn).
  void Finish();

  // The line as drawn after `seconds`: "uploading 12.3/45.6 MB (27%), 3/7
  // files, 4.2 MB/s".
  std::string Line(double seconds) const;

 private:
  using Clock = std::chrono::steady_clock;
  std::string verb_;
  int64_t total_bytes_;
  int total_files_;
  bool enabled_;
  std::ostream& out_;
  Clock::time_point start_ = Clock::now(), last_draw_{};
  int64_t bytes_ = 0;
  int files_ = 0;
  bool drawn_ = false;
};

}  // namespace mg::client
