// Progress marks (server/jobs/progress_mark.h) and the crash-loop rule
// (server/jobs/quarantine.h) on their own, without a server.
#include "server/jobs/quarantine.h"

#include <gtest/gtest.h>

#include <filesystem>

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
