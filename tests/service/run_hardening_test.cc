// Run-side hardening against a live mgserver (issue 12): what a job throws
// ends it FAILED with the message while the server keeps answering; jobs
// that cannot fit are refused before upload; a job that keeps killing the
// server without progress is quarantined, one that progresses between
// kills never is; SIGKILLs at random moments lose no accepted job.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdlib>
#include <filesystem>
#include <random>
#include <thread>

#include "server/jobs/progress_mark.h"
#include "server/util/job_paths.h"
#include "tests/service/harness.h"
#include "tests/service/reason_matcher.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

constexpr int kSize = 16;
// More steps than any test waits for: the job runs until the server dies.
constexpr int kEndless = 1'000'000;

class RunHardening : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = MakeTempDir("mg-run-");
    WriteSyntheticCapture(root_ + "/capture", 3, kSize);
    files_ = ReadFolder(root_ + "/capture");
  }
  void TearDown() override { RemoveTree(root_); }

  grpc::Status Submit(pb::MaterialGan::Stub* stub, pb::JobOptions options,
                      pb::Job* job) {
    pb::SubmitHeader header;
    *header.mutable_options() = options;
    return SubmitFiles(stub, header, files_, job);
  }
  pb::Job Get(pb::MaterialGan::Stub* stub, const std::string& id) {
    auto ctx = Context();
    pb::GetJobRequest req;
    req.set_id(id);
    pb::Job job;
    grpc::Status s = stub->GetJob(ctx.get(), req, &job);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return job;
  }
  // Waits until `id` runs or has finished; true when it has finished.
  bool Finished(pb::MaterialGan::Stub* stub, const std::string& id) {
    for (int i = 0; i < 600; ++i) {
      pb::Job job = Get(stub, id);
      if (job.state() == pb::RUNNING) return false;
      if (job.state() != pb::QUEUED) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ADD_FAILURE() << "job " << id << " neither ran nor finished";
    return true;
  }
  // Waits until the running attempt's progress mark on disk is past every
  // earlier run's (server/jobs/progress_mark.h), so that a kill lands after
  // progress however slow the machine is. The cap is only reached when the
  // run never advances (a run here advances within a second on an idle
  // machine); the caller kills regardless and the restart's verdict decides.
  bool WaitUntilTheRunAdvanced(pb::MaterialGan::Stub* stub,
                               const std::string& data, const std::string& id) {
    // The running attempt's folder (server/util/job_paths.h).
    const std::string path =
        server::AttemptPathsFor(data, id, Get(stub, id).attempts()).progress;
    const auto give_up =
        std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (!server::Advanced(server::ReadProgressMark(path))) {
      if (std::chrono::steady_clock::now() > give_up) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
  }
  // The server answers: a list call succeeds.
  static bool Answers(pb::MaterialGan::Stub* stub) {
    auto ctx = Context();
    pb::ListJobsRequest req;
    pb::ListJobsResponse resp;
    return stub->ListJobs(ctx.get(), req, &resp).ok();
  }
  bool HasMaps(const std::string& data, const std::string& id) {
    const std::string out = data + "/jobs/" + id + "/output";
    for (const char* map : {"dif.png", "nom.png", "rgh.png", "spe.png"}) {
      if (!fs::exists(out + "/" + map)) return false;
    }
    return true;
  }

  std::string root_;
  std::map<std::string, std::string> files_;
};

TEST_F(RunHardening, ThrowInsideJobFailsItAndServerKeepsServing) {
  for (const char* fault : {"throw", "bad_alloc", "cuda_oom"}) {
    SCOPED_TRACE(fault);
    ServerProcess server(root_ + "/data-" + fault);
    {
      ScopedFault injected(fault);  // the server inherits it
      ASSERT_TRUE(server.Start()) << server.log_path();
    }
    auto stub = server.Stub();
    pb::Job job;
    ASSERT_TRUE(Submit(stub.get(), PerPixel(5, kSize), &job).ok());
    pb::Job last;
    ASSERT_TRUE(WaitForState(stub.get(), job.id(), pb::FAILED, 30, &last))
        << pb::JobState_Name(last.state()) << " " << last.error();
    if (std::string(fault) == "throw") {
      EXPECT_NE(last.error().find("INTERNAL"), std::string::npos)
          << last.error();
      EXPECT_NE(last.error().find("stoi (injected fault)"), std::string::npos)
          << last.error();
    } else {
      EXPECT_NE(last.error().find("RESOURCE_EXHAUSTED"), std::string::npos)
          << last.error();
      EXPECT_EQ(last.error_code(), pb::JOB_ERROR_RESOURCE_EXHAUSTED);
    }
    if (std::string(fault) == "cuda_oom") {  // a GPU's c10::OutOfMemoryError
      EXPECT_NE(last.error().find("the device ran out of memory: CUDA out of "
                                  "memory"),
                std::string::npos)
          << last.error();
    }
    EXPECT_TRUE(Answers(stub.get()));
    // The same worker takes the next job: the process and its pool live.
    pb::Job second;
    ASSERT_TRUE(Submit(stub.get(), PerPixel(6, kSize), &second).ok());
    EXPECT_TRUE(WaitForState(stub.get(), second.id(), pb::FAILED, 30));
  }
}

TEST_F(RunHardening, PoisonedPhotoNameNeverReachesAWorker) {
  ServerProcess server(root_ + "/data");
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  auto files = files_;
  files["99999999999.png"] = files["00.png"];
  files.erase("00.png");
  pb::SubmitHeader header;
  *header.mutable_options() = PerPixel(5, kSize);
  pb::Job job;
  grpc::Status s = SubmitFiles(stub.get(), header, files, &job);
  if (s.ok()) {  // accepted: then it must end FAILED with a message
    pb::Job last;
    ASSERT_TRUE(WaitForState(stub.get(), job.id(), pb::FAILED, 30, &last));
    EXPECT_NE(last.error().find("99999999999.png"), std::string::npos);
  } else {
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_THAT(s, HasReason("INVALID_CAPTURE"));
    EXPECT_NE(s.error_message().find("99999999999.png"), std::string::npos)
        << s.error_message();
  }
  EXPECT_TRUE(Answers(stub.get()));
}

TEST_F(RunHardening, JobsThatCannotFitAreRefused) {
  // Caps off: only the memory estimate stands between 8192^2 and the OOM
  // killer. A per-pixel 8192^2 fit of 3 views needs far over 100 GiB.
  ServerProcess uncapped(root_ + "/data", {"--limit-resolution", "0"});
  ASSERT_TRUE(uncapped.Start()) << uncapped.log_path();
  auto stub = uncapped.Stub();
  pb::Job job;
  pb::JobOptions working = PerPixel(5, 8192);
  grpc::Status s = Submit(stub.get(), working, &job);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(s.error_message().find("--max-job-memory"), std::string::npos)
      << s.error_message();
  EXPECT_THAT(s, HasReason("JOB_MEMORY"));
  {
    const client::ErrorDetails d = client::ErrorDetailsOf(s);
    EXPECT_EQ(d.metadata.at("limit"), "--max-job-memory");
    EXPECT_GT(std::stod(d.metadata.at("value")),
              std::stod(d.metadata.at("limit_value")));
    EXPECT_FALSE(d.retry_delay_s.has_value());
  }
  pb::JobOptions refine = PerPixel(5, kSize);
  refine.add_refine_resolutions(8192);
  s = Submit(stub.get(), refine, &job);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(s.error_message().find("refine"), std::string::npos)
      << s.error_message();
  EXPECT_THAT(s, HasReason("JOB_MEMORY"));
  EXPECT_TRUE(Answers(stub.get()));
  uncapped.Kill9();

  // Default caps: the option and the flag are named.
  ServerProcess capped(root_ + "/data2", {"--limit-iterations", "1000",
                                          "--limit-time-budget", "60"});
  ASSERT_TRUE(capped.Start()) << capped.log_path();
  stub = capped.Stub();
  s = Submit(stub.get(), refine, &job);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(s.error_message().find("options.refine_resolutions 8192"),
            std::string::npos)
      << s.error_message();
  EXPECT_NE(s.error_message().find("--limit-resolution"), std::string::npos);
  EXPECT_THAT(s, HasReason("OPTION_OVER_LIMIT"));
  EXPECT_EQ(client::ErrorDetailsOf(s).metadata["field"],
            "options.refine_resolutions");
  s = Submit(stub.get(), PerPixel(1001, kSize), &job);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(s.error_message().find("--limit-iterations"), std::string::npos);
  EXPECT_THAT(s, HasReason("OPTION_OVER_LIMIT"));
  pb::JobOptions budget = PerPixel(5, kSize);
  budget.set_time_budget_s(61);
  s = Submit(stub.get(), budget, &job);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(s.error_message().find("--limit-time-budget"), std::string::npos);
  EXPECT_THAT(s, HasReason("OPTION_OVER_LIMIT"));
  // Within every limit: accepted and run.
  ASSERT_TRUE(Submit(stub.get(), PerPixel(1000, kSize), &job).ok());
  EXPECT_TRUE(WaitForState(stub.get(), job.id(), pb::SUCCEEDED, 60));
}

TEST_F(RunHardening, CrashLoopIsQuarantinedAtStartUp) {
  const std::string data = root_ + "/data";
  const std::vector<std::string> args = {"--max-crashes", "2"};
  // A job that kills the server right after decoding, every run: the first
  // run's mark is its only progress, so runs 2 and 3 count as crashes.
  std::string id;
  {
    ScopedFault fault("sigkill");
    ServerProcess first(data, args);
    ASSERT_TRUE(first.Start()) << first.log_path();
    pb::Job job;
    ASSERT_TRUE(
        Submit(first.Stub().get(), PerPixel(kEndless, kSize), &job).ok());
    id = job.id();
    ASSERT_TRUE(first.DiesWithin(30));
    for (int run = 2; run <= 3; ++run) {
      ServerProcess server(data, args);
      server.Start();  // the recovered job may kill it before it serves
      ASSERT_TRUE(server.DiesWithin(30)) << "run " << run;
    }
  }
  ServerProcess server(data, args);
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  pb::Job job = Get(stub.get(), id);
  EXPECT_EQ(job.state(), pb::FAILED);
  EXPECT_EQ(job.error_code(), pb::JOB_ERROR_CRASH_LOOP);
  EXPECT_EQ(job.crashes(), 2);
  EXPECT_EQ(job.attempts(), 3);
  EXPECT_NE(job.error().find("crashed the server 2 times"), std::string::npos)
      << job.error();
  EXPECT_TRUE(Answers(stub.get()));
}

TEST_F(RunHardening, RunsKilledJustAfterPassingTheMarkAreProgress) {
  const std::string data = root_ + "/data";
  // Marks at most hourly while optimising, so only the first step past the
  // earlier runs is on disk when each run is killed: none counts.
  const std::vector<std::string> args = {"--max-crashes", "1",
                                         "--checkpoint-seconds", "3600"};
  std::string id;
  for (int run = 1; run <= 3; ++run) {
    ServerProcess server(data, args);
    ASSERT_TRUE(server.Start()) << server.log_path();
    auto stub = server.Stub();
    if (id.empty()) {
      pb::Job job;
      ASSERT_TRUE(Submit(stub.get(), PerPixel(kEndless, kSize), &job).ok());
      id = job.id();
    }
    pb::Job last;
    ASSERT_TRUE(WaitForState(stub.get(), id, pb::RUNNING, 30, &last))
        << "run " << run << ": " << pb::JobState_Name(last.state()) << " "
        << last.error();
    EXPECT_EQ(last.crashes(), 0) << "run " << run;
    WaitUntilTheRunAdvanced(stub.get(), data, id);
    server.Kill9();
  }
}

TEST_F(RunHardening, KillsDuringRefinementAreProgress) {
  constexpr int kMainFitSteps = 3000;
  // The main fit at 16^2 ends within seconds; the refinement to 256^2 runs
  // until killed, at a few hundred steps a second. Every run after the first
  // resumes it (the main fit is complete in its checkpoint) and gets further:
  // with --max-crashes 1, one run counted as a crash would fail the job.
  WriteSyntheticCapture(root_ + "/capture256", 3, 256);
  const std::string data = root_ + "/data";
  pb::JobOptions options = PerPixel(kMainFitSteps, 16);
  options.add_refine_resolutions(256);
  options.set_refine_iterations(kEndless);
  std::string id;
  for (int run = 1; run <= 3; ++run) {
    ServerProcess server(
        data, {"--max-crashes", "1", "--checkpoint-seconds", "0.05"});
    ASSERT_TRUE(server.Start()) << server.log_path();
    auto stub = server.Stub();
    if (id.empty()) {
      pb::Job job;
      ASSERT_TRUE(
          SubmitCapture(stub.get(), root_ + "/capture256", options, &job).ok());
      id = job.id();
    }
    pb::Job last;
    const auto give_up =
        std::chrono::steady_clock::now() + std::chrono::seconds(60);
    do {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      last = Get(stub.get(), id);
    } while (last.progress().stage() != "refine" &&
             last.state() != pb::FAILED &&
             std::chrono::steady_clock::now() < give_up);
    ASSERT_EQ(last.progress().stage(), "refine")
        << "run " << run << ": " << pb::JobState_Name(last.state()) << " "
        << last.error();
    EXPECT_EQ(last.crashes(), 0) << "run " << run;
    // Each run advances within a few refinement steps of its resume. A mark
    // that compared bare step numbers across stages would advance only past
    // the main fit's 3000 steps: many seconds of refinement at 256^2.
    WaitUntilTheRunAdvanced(stub.get(), data, id);
    const int step = Get(stub.get(), id).progress().iteration();
    std::printf("run %d advanced by refinement step %d\n", run, step);
    EXPECT_LT(step, kMainFitSteps)
        << "run " << run << " advanced only past the main fit's step count";
    server.Kill9();
  }
}

TEST_F(RunHardening, GracefulHandBacksNeverCount) {
  const std::string data = root_ + "/data";
  const std::vector<std::string> args = {"--max-crashes", "1",
                                         "--checkpoint-seconds", "3600"};
  std::string id;
  for (int run = 1; run <= 3; ++run) {
    ServerProcess server(data, args);
    ASSERT_TRUE(server.Start()) << server.log_path();
    auto stub = server.Stub();
    if (id.empty()) {
      pb::Job job;
      ASSERT_TRUE(Submit(stub.get(), PerPixel(kEndless, kSize), &job).ok());
      id = job.id();
    }
    pb::Job last;
    ASSERT_TRUE(WaitForState(stub.get(), id, pb::RUNNING, 30, &last))
        << "run " << run << ": " << pb::JobState_Name(last.state()) << " "
        << last.error();
    EXPECT_EQ(last.crashes(), 0);
    EXPECT_EQ(server.Terminate(), 0);
  }
}

TEST_F(RunHardening, ProgressBetweenKillsIsNeverQuarantined) {
  const std::string data = root_ + "/data";
  // One crash without progress would quarantine it; every run here gets
  // further than the one before, so none counts.
  const std::vector<std::string> args = {"--max-crashes", "1",
                                         "--checkpoint-seconds", "0.05"};
  std::string id;
  constexpr int kKills = 4;
  for (int run = 1; run <= kKills + 1; ++run) {
    ServerProcess server(data, args);
    ASSERT_TRUE(server.Start()) << server.log_path();
    auto stub = server.Stub();
    if (id.empty()) {
      pb::Job job;
      ASSERT_TRUE(Submit(stub.get(), PerPixel(3000, 32), &job).ok());
      id = job.id();
    }
    pb::Job last;
    if (run <= kKills && !Finished(stub.get(), id)) {
      WaitUntilTheRunAdvanced(stub.get(), data, id);
      server.Kill9();
      continue;
    }
    ASSERT_TRUE(WaitForState(stub.get(), id, pb::SUCCEEDED, 120, &last))
        << pb::JobState_Name(last.state()) << " " << last.error();
    EXPECT_EQ(last.crashes(), 0);
    EXPECT_GE(last.attempts(), 2);
    EXPECT_TRUE(HasMaps(data, id));
    break;
  }
}

TEST_F(RunHardening, RandomKillsLoseNoAcceptedJob) {
  const std::string data = root_ + "/data";
  // Kills at random moments, some before a run makes progress: no
  // quarantine here (its own tests are above), only accepted jobs counted.
  const std::vector<std::string> args = {"--checkpoint-seconds", "0.1",
                                         "--max-crashes", "1000"};
  std::mt19937 rng(12);
  std::uniform_int_distribution<int> pause_ms(700, 2000);
  std::vector<std::string> ids;
  constexpr int kKills = 4;
  for (int round = 0; round <= kKills; ++round) {
    ServerProcess server(data, args);
    ASSERT_TRUE(server.Start()) << server.log_path();
    auto stub = server.Stub();
    if (round < 2) {  // submissions land before some of the kills
      for (int j = 0; j < 2; ++j) {
        pb::Job job;
        pb::JobOptions o = PerPixel(400 + 100 * j, 32);
        o.set_seed(round * 10 + j);
        ASSERT_TRUE(Submit(stub.get(), o, &job).ok());
        ids.push_back(job.id());
      }
    }
    if (round < kKills) {
      std::this_thread::sleep_for(std::chrono::milliseconds(pause_ms(rng)));
      server.Kill9();
      continue;
    }
    for (const std::string& id : ids) {
      pb::Job last;
      EXPECT_TRUE(WaitForState(stub.get(), id, pb::SUCCEEDED, 120, &last))
          << id << ": " << pb::JobState_Name(last.state()) << " "
          << last.error();
      EXPECT_TRUE(HasMaps(data, id)) << id;
    }
    auto ctx = Context();
    pb::ListJobsRequest req;
    pb::ListJobsResponse all;
    ASSERT_TRUE(stub->ListJobs(ctx.get(), req, &all).ok());
    EXPECT_EQ(all.jobs_size(), static_cast<int>(ids.size()));  // none extra
  }
}

}  // namespace
}  // namespace mg::testing
