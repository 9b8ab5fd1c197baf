// How far a job's runs have got, kept durably in DATA/jobs/<id>/progress so
// that start-up can tell a crash loop (the server died and the run got no
// further than the one before) from a job that makes progress between
// kills. Written after decoding, on the first step past the previous runs,
// and then every few seconds of optimisation.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

#include "core/engine/progress.h"
#include "core/engine/status.h"

namespace mg::server {

struct ProgressMark {
  // Positions: -1 nothing yet, 0 decoded, then (segment << 32 | iteration),
  // where a segment is a stretch of steps of one stage, resolution and
  // start. Runs follow the same segments, so positions compare across runs.
  int64_t at_run_start = -1;  // `reached` when the latest run started
  int64_t reached = -1;       // the furthest position any run reached
};

// {-1, -1} when the file is absent or unreadable.
ProgressMark ReadProgressMark(const std::string& path);
// Atomic and fsynced: a mark on disk is one that was reached.
Status WriteProgressMark(const std::string& path, const ProgressMark& mark);
// Records that a run starts from the furthest position so far; called
// before the run is committed as RUNNING.
Status BeginRun(const std::string& path);
// Whether the latest run got further than every run before it.
inline bool Advanced(const ProgressMark& mark) {
  return mark.reached > mark.at_run_start;
}

// Forwards every event to `next` and writes the furthest position to the
// mark file: on Commit, as soon as the run first gets past the mark it
// started from, and then, while optimising, at most every `interval_s`.
class ProgressCheckpoint : public ProgressSink {
 public:
  ProgressCheckpoint(std::string path, ProgressMark mark, double interval_s,
                     ProgressSink* next)
      : path_(std::move(path)),
        mark_(mark),
        interval_s_(interval_s),
        next_(next) {}

  void OnProgress(const ProgressEvent& event) override;
  // Writes the current position now if it is further than the mark.
  Status Commit();

 private:
  using Clock = std::chrono::steady_clock;

  std::string path_;
  ProgressMark mark_;
  double interval_s_;
  ProgressSink* next_;
  int64_t segment_ = 0, position_ = 0;
  std::string segment_key_;
  int last_iteration_ = 0;
  Clock::time_point last_write_ = Clock::now();
};

}  // namespace mg::server
