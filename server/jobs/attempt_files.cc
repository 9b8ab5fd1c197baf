#include "server/jobs/attempt_files.h"

#include <spdlog/spdlog.h>

#include <charconv>
#include <filesystem>
#include <limits>

#include "core/engine/optim/fit_checkpoint.h"
#include "server/events/event_hub.h"
#include "server/jobs/progress_mark.h"
#include "server/util/files.h"
#include "server/util/job_paths.h"

namespace mg::server {

namespace fs = std::filesystem;

namespace {

// The engine's checkpoints of an attempt: checkpoint.pt and its refinement
// checkpoints beside it (core/engine/optim/fit_checkpoint.h), never the
// .tmp a save in progress writes.
bool IsCheckpoint(const fs::path& file, const std::string& main_name) {
  const std::string name = file.filename().string();
  return name.rfind(main_name, 0) == 0 && file.extension().string() != ".tmp";
}

void LinkCheckpoints(const AttemptPaths& from, const AttemptPaths& to) {
  const std::string main_name = fs::path(from.checkpoint).filename().string();
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(from.dir, ec)) {
    if (!entry.is_regular_file(ec) || !IsCheckpoint(entry.path(), main_name)) {
      continue;
    }
    const fs::path dest = fs::path(to.dir) / entry.path().filename();
    std::error_code link_ec;
    fs::create_hard_link(entry.path(), dest, link_ec);
    if (link_ec) fs::copy_file(entry.path(), dest, link_ec);
    // The old run may have replaced the file since it was listed: the
    // attempt resumes from an older step or from the start, never fails.
    if (link_ec) {
      spdlog::warn("cannot take over {}: {}", entry.path().string(),
                   link_ec.message());
    }
  }
}

}  // namespace

std::optional<int> NewestStartedAttempt(const std::string& data_dir,
                                        const std::string& id, int attempt) {
  for (int n = attempt; n >= 0; --n) {
    std::error_code ec;
    if (fs::exists(AttemptPathsFor(data_dir, id, n).progress, ec)) return n;
  }
  return std::nullopt;
}

Status PrepareAttempt(const std::string& data_dir, const std::string& id,
                      int attempt) {
  const AttemptPaths paths = AttemptPathsFor(data_dir, id, attempt);
  RemoveTree(paths.dir);  // a claim never reuses an attempt's number
  // Never the job folder itself: one deleted meanwhile stays gone.
  std::error_code ec;
  fs::create_directory(PathsFor(data_dir, id).attempts, ec);
  if (!ec) fs::create_directory(paths.dir, ec);
  if (ec) {
    return NotFoundError("cannot make " + paths.dir + ": " + ec.message() +
                         " (the job was deleted?)");
  }
  ProgressMark mark;
  if (std::optional<int> from =
          NewestStartedAttempt(data_dir, id, attempt - 1)) {
    const AttemptPaths previous = AttemptPathsFor(data_dir, id, *from);
    LinkCheckpoints(previous, paths);
    mark = ReadProgressMark(previous.progress);
  }
  mark.at_run_start = mark.reached;
  return WriteProgressMark(paths.progress, mark);
}

Status PromoteOutput(const std::string& data_dir, const std::string& id,
                     int attempt) {
  const std::string output = PathsFor(data_dir, id).output;
  RemoveTree(output);
  return DurableRename(AttemptPathsFor(data_dir, id, attempt).output, output);
}

int64_t BytesAfterCommit(const std::string& data_dir, const std::string& id,
                         int attempt) {
  const JobPaths job = PathsFor(data_dir, id);
  // Attempt 0's output is the job's own: nothing moves.
  return TreeBytes(job.dir) - TreeBytes(job.attempts) - TreeBytes(job.output) +
         TreeBytes(AttemptPathsFor(data_dir, id, attempt).output);
}

void RemoveAttempts(const std::string& data_dir, const std::string& id) {
  RemoveTree(PathsFor(data_dir, id).attempts);
  const AttemptPaths legacy = AttemptPathsFor(data_dir, id, 0);
  RemoveFitCheckpoints(legacy.checkpoint);
  RemoveTree(legacy.progress);
}

int RemoveSupersededAttempts(const std::string& data_dir, const JobRecord& r) {
  const std::string& id = r.job.id();
  const int keep_from =
      IsTerminal(r.job.state())
          ? std::numeric_limits<int>::max()
          : NewestStartedAttempt(data_dir, id, r.job.attempts()).value_or(0);
  int removed = 0;
  std::error_code ec;
  for (const auto& entry :
       fs::directory_iterator(PathsFor(data_dir, id).attempts, ec)) {
    int attempt = 0;
    const std::string name = entry.path().filename().string();
    const auto [end, err] =
        std::from_chars(name.data(), name.data() + name.size(), attempt);
    if (err != std::errc() || end != name.data() + name.size()) continue;
    // Newer than `r` too: a claim since it was read may have started one.
    if (attempt >= keep_from) continue;
    RemoveTree(entry.path().string());
    ++removed;
  }
  if (IsTerminal(r.job.state())) RemoveAttempts(data_dir, id);
  return removed;
}

void EndStaleAttempt(JobStore* store, const std::string& data_dir,
                     const std::string& id, int attempt) {
  StatusOr<JobRecord> now = store->Get(id);
  if (now.status().code() == StatusCode::kNotFound) {
    RemoveTree(PathsFor(data_dir, id).dir);
    return;
  }
  if (!now.ok()) return;  // unknown: keep what may still be resumed from
  const bool superseded =
      IsTerminal(now->job.state()) ||
      NewestStartedAttempt(data_dir, id, now->job.attempts()).value_or(0) >
          attempt;
  if (!superseded) return;
  RemoveTree(AttemptPathsFor(data_dir, id, attempt).dir);
  std::error_code ec;
  fs::remove(PathsFor(data_dir, id).attempts, ec);  // only when left empty
}

}  // namespace mg::server
