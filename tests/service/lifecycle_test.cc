// Cancellation in every state and restart safety: kill -9 mid-job loses no
// accepted job; queued jobs stay queued; the interrupted one runs again.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <thread>

#include "tests/service/harness.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

constexpr int kSize = 32;
// Far more steps than a test waits for: such a job is "running" until it
// is cancelled or the server dies.
constexpr int kEndless = 1'000'000;

class Lifecycle : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = MakeTempDir("mg-life-");
    WriteSyntheticCapture(root_ + "/capture", 3, kSize);
    files_ = ReadFolder(root_ + "/capture");
  }
  void TearDown() override { RemoveTree(root_); }

  pb::Job Submit(pb::MaterialGan::Stub* stub, int iterations, int seed) {
    pb::SubmitHeader header;
    *header.mutable_options() = PerPixel(iterations, kSize);
    header.mutable_options()->set_seed(seed);
    pb::Job job;
    grpc::Status s = SubmitFiles(stub, header, files_, &job);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return job;
  }
  pb::Job Cancel(pb::MaterialGan::Stub* stub, const std::string& id) {
    auto ctx = Context();
    pb::CancelJobRequest req;
    req.set_id(id);
    pb::Job job;
    EXPECT_TRUE(stub->CancelJob(ctx.get(), req, &job).ok());
    return job;
  }

  std::string root_;
  std::map<std::string, std::string> files_;
};

TEST_F(Lifecycle, CancelQueuedAndRunning) {
  ServerProcess server(root_ + "/data", {"--workers", "1"});
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  pb::Job running = Submit(stub.get(), kEndless, 1);
  pb::Job queued = Submit(stub.get(), 5, 2);
  ASSERT_TRUE(WaitForState(stub.get(), running.id(), pb::RUNNING, 30));

  // The single worker is busy, so the second job is still queued.
  pb::Job after = Cancel(stub.get(), queued.id());
  EXPECT_EQ(after.state(), pb::CANCELLED);

  Cancel(stub.get(), running.id());
  pb::Job last;
  EXPECT_TRUE(WaitForState(stub.get(), running.id(), pb::CANCELLED, 20, &last))
      << pb::JobState_Name(last.state()) << " " << last.error();

  // Cancelling a finished job is a no-op that returns it unchanged, and
  // mgclient watch exits 9 for a cancelled job.
  EXPECT_EQ(Cancel(stub.get(), queued.id()).state(), pb::CANCELLED);
  ClientResult w =
      RunClient({"--server", server.address(), "watch", running.id()});
  EXPECT_EQ(w.exit_code, 9) << w.err;
}

TEST_F(Lifecycle, KillDashNineLosesNoAcceptedJob) {
  const std::string data = root_ + "/data";
  std::string interrupted, waiting1, waiting2;
  {
    ServerProcess server(data, {"--workers", "1"});
    ASSERT_TRUE(server.Start()) << server.log_path();
    auto stub = server.Stub();
    interrupted = Submit(stub.get(), kEndless, 1).id();
    waiting1 = Submit(stub.get(), 5, 2).id();
    waiting2 = Submit(stub.get(), 5, 3).id();
    ASSERT_TRUE(WaitForState(stub.get(), interrupted, pb::RUNNING, 30));
    server.Kill9();
  }
  ServerProcess server(data, {"--workers", "1"});
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  // The interrupted job runs again (attempt 2); the others are still queued
  // behind it.
  pb::Job job;
  ASSERT_TRUE(WaitForState(stub.get(), interrupted, pb::RUNNING, 30, &job));
  EXPECT_EQ(job.attempts(), 2);
  for (const std::string& id : {waiting1, waiting2}) {
    EXPECT_TRUE(WaitForState(stub.get(), id, pb::QUEUED, 1)) << id;
  }
  Cancel(stub.get(), interrupted);
  for (const std::string& id : {waiting1, waiting2}) {
    pb::Job done;
    EXPECT_TRUE(WaitForState(stub.get(), id, pb::SUCCEEDED, 60, &done))
        << id << " " << pb::JobState_Name(done.state()) << " " << done.error();
  }
}

// Steps of the endless job until its stream shows `iteration`; then the
// highest iteration seen.
int WatchUntilStep(pb::MaterialGan::Stub* stub, const std::string& id,
                   int iteration) {
  auto ctx = Context();
  pb::WatchJobRequest req;
  req.set_id(id);
  auto reader = stub->WatchJob(ctx.get(), req);
  pb::JobEvent e;
  int seen = 0;
  while (seen < iteration && reader->Read(&e))
    if (e.kind() == pb::PROGRESS && e.stage() == "optimise")
      seen = std::max(seen, e.iteration());
  ctx->TryCancel();
  return seen;
}

// kill -9 past several checkpoints: the second run starts from the last
// checkpoint, so its first step is past it, never step 1 again.
TEST_F(Lifecycle, RestartedJobResumesPastItsCheckpoint) {
  // 128^2 steps take milliseconds: slow enough that the watcher below
  // joins long before the event history would drop the run's first steps.
  WriteSyntheticCapture(root_ + "/large", 3, 128);
  files_ = ReadFolder(root_ + "/large");
  const std::string data = root_ + "/data";
  std::string id;
  int before_kill = 0;
  {
    ServerProcess server(data, {"--workers", "1"});
    ASSERT_TRUE(server.Start()) << server.log_path();
    auto stub = server.Stub();
    pb::SubmitHeader header;
    *header.mutable_options() = PerPixel(kEndless, 128);
    pb::Job job;
    ASSERT_TRUE(SubmitFiles(stub.get(), header, files_, &job).ok());
    id = job.id();
    // The engine checkpoints every 50 steps at most (job_runner.cc).
    before_kill = WatchUntilStep(stub.get(), id, 120);
    ASSERT_GE(before_kill, 120) << server.log_path();
    server.Kill9();
  }
  ServerProcess server(data, {"--workers", "1"});
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  auto ctx = Context();
  pb::WatchJobRequest req;
  req.set_id(id);
  auto reader = stub->WatchJob(ctx.get(), req);
  pb::JobEvent e;
  int first = 0;
  while (first == 0 && reader->Read(&e))
    if (e.kind() == pb::PROGRESS && e.stage() == "optimise" &&
        e.iteration() > 0)
      first = e.iteration();
  ctx->TryCancel();
  EXPECT_GT(first, 50) << "the second run started over";
  EXPECT_LE(first, before_kill + 1) << "resumed past where the first stopped";
  pb::Job job;
  ASSERT_TRUE(WaitForState(stub.get(), id, pb::RUNNING, 5, &job));
  EXPECT_EQ(job.attempts(), 2);
  Cancel(stub.get(), id);
  EXPECT_TRUE(WaitForState(stub.get(), id, pb::CANCELLED, 20));
}

TEST_F(Lifecycle, GracefulShutdownKeepsRunningJobQueued) {
  const std::string data = root_ + "/data";
  std::string id;
  {
    ServerProcess server(data, {"--workers", "1"});
    ASSERT_TRUE(server.Start()) << server.log_path();
    auto stub = server.Stub();
    id = Submit(stub.get(), kEndless, 1).id();
    ASSERT_TRUE(WaitForState(stub.get(), id, pb::RUNNING, 30));
    EXPECT_EQ(server.Terminate(), 0);
  }
  ServerProcess server(data, {"--workers", "1"});
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  EXPECT_TRUE(WaitForState(stub.get(), id, pb::RUNNING, 30));
  Cancel(stub.get(), id);
  EXPECT_TRUE(WaitForState(stub.get(), id, pb::CANCELLED, 20));
}

// Finished jobs older than --retention-hours go at the next sweep (one at
// start-up); unfinished ones stay whatever their age.
TEST_F(Lifecycle, RetentionDeletesOnlyFinishedJobsPastTheirTime) {
  const std::string data = root_ + "/data";
  // 0.0003 h is about a second.
  const std::vector<std::string> args = {"--workers", "1", "--retention-hours",
                                         "0.0003"};
  std::string done, running;
  {
    ServerProcess server(data, args);
    ASSERT_TRUE(server.Start()) << server.log_path();
    auto stub = server.Stub();
    done = Submit(stub.get(), 3, 1).id();
    ASSERT_TRUE(WaitForState(stub.get(), done, pb::SUCCEEDED, 60));
    running = Submit(stub.get(), kEndless, 2).id();
    ASSERT_TRUE(WaitForState(stub.get(), running, pb::RUNNING, 30));
    std::this_thread::sleep_for(std::chrono::seconds(2));
    ASSERT_EQ(server.Terminate(), 0);
  }
  ServerProcess server(data, args);
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  pb::Job job;
  EXPECT_TRUE(WaitForState(stub.get(), running, pb::RUNNING, 30, &job))
      << pb::JobState_Name(job.state());
  // The sweep runs as the server starts; give it a moment.
  bool gone = false;
  for (int i = 0; i < 100 && !gone; ++i) {
    auto ctx = Context();
    pb::GetJobRequest req;
    req.set_id(done);
    gone = stub->GetJob(ctx.get(), req, &job).error_code() ==
           grpc::StatusCode::NOT_FOUND;
    if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(gone) << "job past retention still there";
  EXPECT_FALSE(fs::exists(fs::path(data) / "jobs" / done));
  EXPECT_TRUE(fs::exists(fs::path(data) / "jobs" / running));
  Cancel(stub.get(), running);
  EXPECT_TRUE(WaitForState(stub.get(), running, pb::CANCELLED, 20));
}

TEST_F(Lifecycle, DeleteRemovesFiles) {
  ServerProcess server(root_ + "/data", {"--workers", "1"});
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  pb::Job job = Submit(stub.get(), 5, 1);
  ASSERT_TRUE(WaitForState(stub.get(), job.id(), pb::SUCCEEDED, 60));
  const fs::path dir = fs::path(root_) / "data" / "jobs" / job.id();
  EXPECT_TRUE(fs::exists(dir / "output" / "dif.png"));
  ClientResult r =
      RunClient({"--server", server.address(), "delete", job.id()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(fs::exists(dir));
  EXPECT_EQ(
      RunClient({"--server", server.address(), "get", job.id()}).exit_code,
      6);  // NOT_FOUND
}

}  // namespace
}  // namespace mg::testing
