// Progress marks (server/jobs/progress_mark.h) and the crash-loop rule
// (server/jobs/quarantine.h) on their own, without a server.
#include "server/jobs/quarantine.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "server/jobs/progress_mark.h"
#include "tests/service/harness.h"

namespace mg::server {
namespace {

namespace fs = std::filesystem;

class RecordingSink : public ProgressSink {
 public:
  void OnProgress(const ProgressEvent&) override { ++events; }
  int events = 0;
};

ProgressEvent Step(const std::string& stage, int iteration) {
  ProgressEvent e;
  e.stage = stage;
  e.resolution = 32;
  e.iteration = iteration;
  return e;
}

class Quarantine : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = mg::testing::MakeTempDir("mg-mark-");
    path_ = dir_ + "/progress";
  }
  void TearDown() override { fs::remove_all(dir_); }
  // One run: BeginRun, then `steps` optimiser steps of stage "optimise"
  // from `from`, each written (interval 0).
  void Run(int from, int steps) {
    ASSERT_TRUE(BeginRun(path_).ok());
    RecordingSink next;
    ProgressCheckpoint checkpoint(path_, ReadProgressMark(path_), 0, &next);
    checkpoint.OnProgress(Step("decode", 0));
    ASSERT_TRUE(checkpoint.Commit().ok());
    for (int i = from + 1; i <= from + steps; ++i) {
      checkpoint.OnProgress(Step("optimise", i));
    }
    EXPECT_EQ(next.events, steps + 1);  // everything is forwarded
  }
  std::string dir_, path_;
};

TEST_F(Quarantine, MarksCompareAcrossRuns) {
  EXPECT_EQ(ReadProgressMark(path_).reached, -1);  // absent
  Run(0, 30);
  const ProgressMark first = ReadProgressMark(path_);
  EXPECT_TRUE(Advanced(first));
  // Resumed from a checkpoint at step 20, it gets to 40: further.
  Run(20, 20);
  const ProgressMark second = ReadProgressMark(path_);
  EXPECT_TRUE(Advanced(second));
  EXPECT_GT(second.reached, first.reached);
  // Resumed at 20 again, it dies at 35: not past 40.
  Run(20, 15);
  EXPECT_FALSE(Advanced(ReadProgressMark(path_)));
  EXPECT_EQ(ReadProgressMark(path_).reached, second.reached);
}

TEST_F(Quarantine, OnlyRunsWithoutProgressCountAndTheyReset) {
  JobRecord r;
  r.job.set_id("j");
  r.job.set_state(pb::RUNNING);
  Run(0, 10);
  EXPECT_FALSE(QuarantineIfCrashLoop(&r, path_, 2, 1000));
  EXPECT_EQ(r.job.crashes(), 0);
  Run(0, 5);  // no further than before
  EXPECT_FALSE(QuarantineIfCrashLoop(&r, path_, 2, 1000));
  EXPECT_EQ(r.job.crashes(), 1);
  Run(0, 20);  // progress resets the count
  EXPECT_FALSE(QuarantineIfCrashLoop(&r, path_, 2, 1000));
  EXPECT_EQ(r.job.crashes(), 0);
  Run(0, 3);
  EXPECT_FALSE(QuarantineIfCrashLoop(&r, path_, 2, 1000));
  Run(0, 3);
  EXPECT_TRUE(QuarantineIfCrashLoop(&r, path_, 2, 1000));
  EXPECT_EQ(r.job.state(), pb::FAILED);
  EXPECT_EQ(r.job.error_code(), pb::JOB_ERROR_CRASH_LOOP);
  EXPECT_EQ(r.job.finished_unix_ms(), 1000);
  EXPECT_NE(r.job.error().find("crashed the server 2 times"),
            std::string::npos);
}

// What one run of a job reports, as Reconstruct does: each stage announced
// (a kStage event), then its steps from `first` to `last`; `last` 0 means
// the stage announced and then the run died.
struct StageRun {
  std::string stage, start;
  int resolution, first, last;
};

ProgressMark RunStages(const std::string& path,
                       const std::vector<StageRun>& stages) {
  EXPECT_TRUE(BeginRun(path).ok());
  RecordingSink next;
  ProgressCheckpoint checkpoint(path, ReadProgressMark(path), 0, &next);
  checkpoint.OnProgress(Step("decode", 0));
  EXPECT_TRUE(checkpoint.Commit().ok());
  for (const StageRun& s : stages) {
    ProgressEvent announce;
    announce.kind = ProgressKind::kStage;
    announce.stage = s.stage;
    announce.start = s.start;
    announce.resolution = s.resolution;
    checkpoint.OnProgress(announce);
    for (int i = s.first; i <= s.last && s.last > 0; ++i) {
      ProgressEvent e = announce;
      e.kind = ProgressKind::kStep;
      e.iteration = i;
      checkpoint.OnProgress(e);
    }
  }
  return ReadProgressMark(path);
}

TEST_F(Quarantine, MarksFollowStagesSoAKillDuringRefinementIsProgress) {
  // Run 1: both trials, the main fit to step 300, then killed at step 30 of
  // the refinement to 512^2.
  const StageRun trial{"trial", "mean+specular", 256, 1, 80};
  const StageRun main_fit{"optimise", "mean", 256, 1, 300};
  ProgressMark first =
      RunStages(path_, {trial, main_fit, {"refine", "mean", 512, 1, 30}});
  ASSERT_TRUE(Advanced(first));
  // Run 2 redoes the trials (they keep no checkpoint), finds the main fit
  // done in its checkpoint (announced, no steps) and resumes the refinement
  // at step 21: a few steps past 30 is further, although 35 < 300 and the
  // trials ended lower than where run 1 stopped.
  StageRun main_done = main_fit;
  main_done.last = 0;
  const ProgressMark second =
      RunStages(path_, {trial, main_done, {"refine", "mean", 512, 21, 35}});
  EXPECT_TRUE(Advanced(second)) << "a kill during refinement is no crash";
  EXPECT_GT(second.reached, first.reached);
  // Run 3 dies during the trials again: behind the refinement, a crash.
  const ProgressMark third =
      RunStages(path_, {{"trial", "mean+specular", 256, 1, 80}});
  EXPECT_FALSE(Advanced(third));
  EXPECT_EQ(third.reached, second.reached);
  // Run 4 gets to the next refinement, 1024^2: further than any step of
  // 512^2, whatever the step numbers.
  const ProgressMark fourth =
      RunStages(path_, {trial,
                        main_done,
                        {"refine", "mean", 512, 36, 0},
                        {"refine", "mean", 1024, 1, 2}});
  EXPECT_TRUE(Advanced(fourth));
}

TEST_F(Quarantine, WritesAreThrottledWhileOptimising) {
  ASSERT_TRUE(BeginRun(path_).ok());
  RecordingSink next;
  ProgressCheckpoint checkpoint(path_, ReadProgressMark(path_), 3600, &next);
  checkpoint.OnProgress(Step("decode", 0));
  ASSERT_TRUE(checkpoint.Commit().ok());  // after decoding: always
  const int64_t decoded = ReadProgressMark(path_).reached;
  for (int i = 1; i <= 100; ++i) checkpoint.OnProgress(Step("optimise", i));
  EXPECT_EQ(ReadProgressMark(path_).reached, decoded);  // within the hour
  ASSERT_TRUE(checkpoint.Commit().ok());
  EXPECT_GT(ReadProgressMark(path_).reached, decoded);
}

TEST_F(Quarantine, TheFirstStepPastEarlierRunsIsWrittenAtOnce) {
  Run(0, 30);  // an earlier run got to step 30
  const int64_t earlier = ReadProgressMark(path_).reached;
  ASSERT_TRUE(BeginRun(path_).ok());
  RecordingSink next;
  ProgressCheckpoint checkpoint(path_, ReadProgressMark(path_), 3600, &next);
  checkpoint.OnProgress(Step("decode", 0));
  ASSERT_TRUE(checkpoint.Commit().ok());
  // Resumed at 20: nothing to write until it passes 30, then at once, so a
  // kill right after step 31 still leaves an advanced mark.
  for (int i = 21; i <= 30; ++i) checkpoint.OnProgress(Step("optimise", i));
  EXPECT_FALSE(Advanced(ReadProgressMark(path_)));
  checkpoint.OnProgress(Step("optimise", 31));
  const ProgressMark passed = ReadProgressMark(path_);
  EXPECT_TRUE(Advanced(passed));
  EXPECT_GT(passed.reached, earlier);
  // After that, throttled again (within the hour).
  for (int i = 32; i <= 60; ++i) checkpoint.OnProgress(Step("optimise", i));
  EXPECT_EQ(ReadProgressMark(path_).reached, passed.reached);
}

}  // namespace
}  // namespace mg::server
