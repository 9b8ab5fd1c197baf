#include "server/jobs/progress_mark.h"

#include <spdlog/spdlog.h>

#include <fstream>

#include "server/util/files.h"

namespace mg::server {

ProgressMark ReadProgressMark(const std::string& path) {
  ProgressMark mark;
  std::ifstream in(path);
  ProgressMark read;
  if (in >> read.at_run_start >> read.reached) mark = read;
  return mark;
}

Status WriteProgressMark(const std::string& path, const ProgressMark& mark) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << mark.at_run_start << " " << mark.reached << "\n";
    if (!out.flush()) return InternalError("cannot write " + tmp);
  }
  MG_RETURN_IF_ERROR(SyncPath(tmp));
  return DurableRename(tmp, path);
}

Status BeginRun(const std::string& path) {
  ProgressMark mark = ReadProgressMark(path);
  mark.at_run_start = mark.reached;
  return WriteProgressMark(path, mark);
}

void ProgressCheckpoint::OnProgress(const ProgressEvent& e) {
  next_->OnProgress(e);
  const std::string key =
      e.stage + "|" + std::to_string(e.resolution) + "|" + e.start;
  if (key != segment_key_ || e.iteration < last_iteration_) {
    ++segment_;
    segment_key_ = key;
  }
  last_iteration_ = e.iteration;
  position_ = (segment_ << 32) | e.iteration;
  const double since =
      std::chrono::duration<double>(Clock::now() - last_write_).count();
  // The first step past every earlier run is written at once: a run killed
  // soon after it got further still counts as progress (quarantine.h).
  const bool first_advance = !Advanced(mark_) && position_ > mark_.reached;
  if (first_advance || (e.iteration > 0 && since >= interval_s_)) {
    if (Status s = Commit(); !s.ok()) {
      spdlog::warn("progress checkpoint: {}", s.ToString());
    }
  }
}

Status ProgressCheckpoint::Commit() {
  last_write_ = Clock::now();
  if (position_ <= mark_.reached) return OkStatus();
  ProgressMark next = mark_;
  next.reached = position_;
  MG_RETURN_IF_ERROR(WriteProgressMark(path_, next));
  mark_ = next;
  return OkStatus();
}

}  // namespace mg::server
