// The job queue (claims, leases, cancels, the event log of
// server/store/job_store.h) on both stores, with two store instances on one
// database standing for two replicas: the SQLite file opened twice, and a
// throw-away PostgreSQL.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <thread>

#include "server/jobs/attempt_files.h"
#include "server/jobs/orphan_sweep.h"
#include "server/jobs/progress_mark.h"
#include "server/jobs/quarantine.h"
#include "server/store/pg_connection.h"
#include "server/store/pg_job_store.h"
#include "server/store/sqlite_job_store.h"
#include "server/util/error_reason.h"
#include "server/util/job_paths.h"
#include "tests/service/harness.h"
#include "tests/service/postgres_server.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;
using server::AttemptPathsFor;
using server::JobRecord;
using server::JobStore;
using server::PathsFor;

constexpr int64_t kLeaseMs = 60'000;

// Replaces `path` by rename, as every writer of a run's files does.
void WriteText(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path + ".tmp") << text;
  fs::rename(path + ".tmp", path);
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

class JobQueueContract : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    root_ = MakeTempDir("mg-queue-");
    if (GetParam() == "postgresql") {
      MG_REQUIRE_POSTGRES(pg_);
      url_ = pg_->NewDatabase();
    }
    a_ = OpenStore("replica-a");
    b_ = OpenStore("replica-b");
    ASSERT_TRUE(a_ && b_);
  }
  void TearDown() override {
    a_.reset();
    b_.reset();
    pg_.reset();
    RemoveTree(root_);
  }
  std::string MarkPath(const std::string& id) const {
    return root_ + "/mark-" + id;
  }
  // The scheduler's verdict (Scheduler::QuarantineIfCrashed) on marks kept
  // in root_/mark-<id>.
  JobStore::CrashVerdict Verdict(int max_crashes) const {
    return [this, max_crashes](JobRecord* r) {
      return server::QuarantineIfCrashLoop(r, MarkPath(r->job.id()),
                                           max_crashes, 1000);
    };
  }
  std::unique_ptr<JobStore> OpenStore(const std::string& replica) {
    if (GetParam() == "sqlite") {
      auto s = server::SqliteJobStore::Open(root_ + "/jobs.db", replica);
      EXPECT_TRUE(s.ok()) << s.status().ToString();
      return s.ok() ? std::move(s).value() : nullptr;
    }
    auto s = server::PgJobStore::Open(url_, replica);
    EXPECT_TRUE(s.ok()) << s.status().ToString();
    return s.ok() ? std::move(s).value() : nullptr;
  }
  void Queue(const std::string& id, const std::string& tenant = "t") {
    JobRecord r;
    r.job.set_id(id);
    r.job.set_state(pb::QUEUED);
    r.tenant = tenant;
    ASSERT_TRUE(a_->Insert(&r).ok());
  }
  // Queues `id`, claims it through a_ with a 1 ms lease and lets b_ send
  // it back to the queue: *stale is a_'s claim, *requeued b_'s result.
  void ClaimAndLetTheLeaseExpire(const std::string& id, JobRecord* stale,
                                 JobRecord* requeued) {
    Queue(id);
    auto got = a_->Claim(/*lease_ms=*/1);
    ASSERT_TRUE(got.ok() && got->has_value());
    *stale = **got;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    auto back = b_->RequeueExpired(Verdict(/*max_crashes=*/3));
    ASSERT_TRUE(back.ok());
    ASSERT_EQ(back->size(), 1u);
    *requeued = (*back)[0];
  }
  // Claims through `store` and returns the job's id ("" for none).
  std::string ClaimId(JobStore* store) {
    auto got = store->Claim(kLeaseMs);
    EXPECT_TRUE(got.ok()) << got.status().ToString();
    return got.ok() && got->has_value() ? (*got)->job.id() : "";
  }
  void Finish(JobStore* store, const std::string& id) {
    JobRecord r = store->Get(id).value();
    r.job.set_state(pb::SUCCEEDED);
    ASSERT_TRUE(store->Update(r).ok()) << id;
  }

  std::string root_;
  std::unique_ptr<PostgresServer> pg_;
  std::string url_;
  std::unique_ptr<JobStore> a_, b_;
};

TEST_P(JobQueueContract, ReopeningKeepsTheSchemaVersion) {
  a_.reset();
  a_ = OpenStore("replica-a");  // finds the current version: migrates nothing
  ASSERT_TRUE(a_);
  Queue("x");
  EXPECT_TRUE(b_->Get("x").ok());
}

TEST_P(JobQueueContract, ARestartedReplicaTakesItsDeadRunsBackAtOnce) {
  Queue("j");
  ASSERT_TRUE(a_->RegisterReplica(kLeaseMs).ok());
  ASSERT_TRUE(a_->Claim(kLeaseMs)->has_value());
  // The process dies; its registration ends (on PostgreSQL by expiring,
  // here by retiring it) long before the job's lease would.
  ASSERT_TRUE(a_->RetireReplica().ok());
  a_.reset();
  a_ = OpenStore("replica-a");
  ASSERT_TRUE(a_);
  ASSERT_TRUE(a_->RegisterReplica(kLeaseMs).ok());
  auto requeued = a_->RequeueExpired(Verdict(/*max_crashes=*/3));
  ASSERT_TRUE(requeued.ok()) << requeued.status().ToString();
  ASSERT_EQ(requeued->size(), 1u);
  EXPECT_EQ((*requeued)[0].job.state(), pb::QUEUED);
  EXPECT_EQ(b_->Get("j")->job.state(), pb::QUEUED);
}

TEST_P(JobQueueContract, ClaimsTheOldestQueuedJobOnce) {
  Queue("first");
  Queue("second");
  auto got = a_->Claim(kLeaseMs);
  ASSERT_TRUE(got.ok() && got->has_value()) << got.status().ToString();
  EXPECT_EQ((*got)->job.id(), "first");
  EXPECT_EQ((*got)->job.state(), pb::RUNNING);
  EXPECT_EQ((*got)->job.replica(), "replica-a");
  EXPECT_EQ((*got)->job.attempts(), 1);
  auto next = b_->Claim(kLeaseMs);
  ASSERT_TRUE(next.ok() && next->has_value());
  EXPECT_EQ((*next)->job.id(), "second");
  auto none = a_->Claim(kLeaseMs);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
  EXPECT_EQ(b_->Get("first")->job.replica(), "replica-a");
}

TEST_P(JobQueueContract, ConcurrentClaimsNeverShareAJob) {
  constexpr int kJobs = 60;
  for (int i = 0; i < kJobs; ++i) Queue("job" + std::to_string(i));
  std::mutex mu;
  std::multiset<std::string> claimed;
  std::vector<std::thread> threads;
  for (JobStore* store : {a_.get(), b_.get()}) {
    threads.emplace_back([&, store] {
      while (true) {
        auto got = store->Claim(kLeaseMs);
        ASSERT_TRUE(got.ok()) << got.status().ToString();
        if (!got->has_value()) return;
        std::lock_guard<std::mutex> lock(mu);
        claimed.insert((*got)->job.id());
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(claimed.size(), static_cast<size_t>(kJobs));
  EXPECT_EQ(std::set<std::string>(claimed.begin(), claimed.end()).size(),
            static_cast<size_t>(kJobs));
}

TEST_P(JobQueueContract, AnExpiredLeaseRequeuesAndTheOldRunCannotCommit) {
  JobRecord stale, requeued;
  ASSERT_NO_FATAL_FAILURE(ClaimAndLetTheLeaseExpire("j", &stale, &requeued));
  EXPECT_EQ(requeued.job.state(), pb::QUEUED);
  EXPECT_EQ(requeued.job.crashes(), 1);

  auto resumed = b_->Claim(kLeaseMs);
  ASSERT_TRUE(resumed.ok() && resumed->has_value());
  EXPECT_EQ((*resumed)->job.attempts(), 2);
  // The first replica's late commit must not overwrite the new run.
  stale.job.set_state(pb::SUCCEEDED);
  EXPECT_EQ(a_->Update(stale).code(), StatusCode::kAborted);
  auto renewed = a_->Renew({{"j", stale.job.attempts()}}, kLeaseMs);
  ASSERT_TRUE(renewed.ok());
  EXPECT_FALSE((*renewed)[0].held);
  JobRecord run = **resumed;
  run.job.set_state(pb::SUCCEEDED);
  ASSERT_TRUE(b_->Update(run).ok());
  EXPECT_EQ(a_->Get("j")->job.state(), pb::SUCCEEDED);
}

TEST_P(JobQueueContract, AClaimKeepsACancelThatIsPending) {
  // Cancelled while running on a replica that then died: the next attempt
  // learns of the cancel at its first renewal instead of running on.
  Queue("j");
  auto got = a_->Claim(/*lease_ms=*/1);
  ASSERT_TRUE(got.ok() && got->has_value());
  ASSERT_TRUE(b_->RequestCancel("j").ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  auto back = b_->RequeueExpired(Verdict(/*max_crashes=*/3));
  ASSERT_TRUE(back.ok());
  ASSERT_EQ(back->size(), 1u);
  ASSERT_EQ(ClaimId(b_.get()), "j");
  auto renewed = b_->Renew({{"j", 2}}, kLeaseMs);
  ASSERT_TRUE(renewed.ok());
  ASSERT_EQ(renewed->size(), 1u);
  EXPECT_TRUE((*renewed)[0].held);
  EXPECT_TRUE((*renewed)[0].cancel_requested);
}

TEST_P(JobQueueContract, AStaleAttemptOfTheSameReplicaNameCannotCommit) {
  // A replica restarted under its old name runs the job again as attempt 2
  // while the old process lives on: its late commit of attempt 1 fails
  // although the replica names match. The attempt fences it.
  JobRecord stale, requeued;
  ASSERT_NO_FATAL_FAILURE(ClaimAndLetTheLeaseExpire("j", &stale, &requeued));
  std::unique_ptr<JobStore> restarted = OpenStore("replica-a");
  ASSERT_TRUE(restarted);
  auto resumed = restarted->Claim(kLeaseMs);
  ASSERT_TRUE(resumed.ok() && resumed->has_value());
  EXPECT_EQ((*resumed)->job.replica(), stale.job.replica());
  EXPECT_EQ((*resumed)->job.attempts(), 2);

  stale.job.set_state(pb::SUCCEEDED);
  EXPECT_EQ(a_->Update(stale).code(), StatusCode::kAborted);
  EXPECT_EQ(a_->Get("j")->job.state(), pb::RUNNING);
  JobRecord run = **resumed;
  run.job.set_state(pb::SUCCEEDED);
  ASSERT_TRUE(restarted->Update(run).ok());
  EXPECT_EQ(b_->Get("j")->job.state(), pb::SUCCEEDED);
}

TEST_P(JobQueueContract, TheSameAttemptOnAnotherReplicaCannotCommit) {
  // The replica fences on its own: with the attempt count unchanged (the row
  // rewritten by hand, as no claim does) a commit from a replica that no
  // longer holds the job fails.
  Queue("j");
  auto got = a_->Claim(kLeaseMs);
  ASSERT_TRUE(got.ok() && got->has_value());
  JobRecord held = **got;
  const std::string takeover =
      "UPDATE jobs SET replica = 'replica-b' WHERE id = 'j'";
  if (GetParam() == "sqlite") {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open((root_ + "/jobs.db").c_str(), &db), SQLITE_OK);
    EXPECT_EQ(sqlite3_exec(db, takeover.c_str(), nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  } else {
    auto db = server::PgConnection::Open(url_);
    ASSERT_TRUE(db.ok()) << db.status().ToString();
    ASSERT_TRUE((*db)->Exec(takeover).ok());
  }
  EXPECT_EQ(a_->Get("j")->job.attempts(), held.job.attempts());
  held.job.set_state(pb::SUCCEEDED);
  EXPECT_EQ(a_->Update(held).code(), StatusCode::kAborted);
  EXPECT_EQ(b_->Get("j")->job.state(), pb::RUNNING);
}

TEST_P(JobQueueContract, CrashesAcrossReplicasQuarantineAtTheLimit) {
  Queue("poison");
  for (int crash = 1; crash <= 2; ++crash) {
    JobStore* runner = crash % 2 ? a_.get() : b_.get();
    ASSERT_TRUE(runner->Claim(1)->has_value());
    // Each run starts where the last one got and dies before its next mark.
    ASSERT_TRUE(server::BeginRun(MarkPath("poison")).ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    auto changed = a_->RequeueExpired(Verdict(/*max_crashes=*/2));
    ASSERT_TRUE(changed.ok());
    ASSERT_EQ(changed->size(), 1u);
    EXPECT_EQ((*changed)[0].job.crashes(), crash);
    EXPECT_TRUE((*changed)[0].job.replica().empty());
  }
  auto job = a_->Get("poison");
  EXPECT_EQ(job->job.state(), pb::FAILED);
  EXPECT_EQ(job->job.error_code(), pb::JOB_ERROR_CRASH_LOOP);
  EXPECT_NE(job->job.error().find("crashed the server 2 times"),
            std::string::npos)
      << job->job.error();
  EXPECT_FALSE(b_->Claim(kLeaseMs)->has_value()) << "quarantined job ran";
}

TEST_P(JobQueueContract, ARunThatAdvancedIsNoCrash) {
  Queue("slow");
  const std::string mark = MarkPath("slow");
  // Two earlier deaths without progress: one more would quarantine it.
  for (int crash = 1; crash <= 2; ++crash) {
    ASSERT_TRUE(a_->Claim(1)->has_value());
    ASSERT_TRUE(server::BeginRun(mark).ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    auto changed = b_->RequeueExpired(Verdict(/*max_crashes=*/3));
    ASSERT_TRUE(changed.ok() && changed->size() == 1u);
    EXPECT_EQ((*changed)[0].job.crashes(), crash);
  }
  // This run gets past its start (decoded, then steps) before it dies.
  ASSERT_TRUE(a_->Claim(1)->has_value());
  ASSERT_TRUE(server::BeginRun(mark).ok());
  server::ProgressMark advanced = server::ReadProgressMark(mark);
  advanced.reached = (int64_t{1} << 32) | 40;
  ASSERT_TRUE(server::WriteProgressMark(mark, advanced).ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  auto changed = b_->RequeueExpired(Verdict(/*max_crashes=*/3));
  ASSERT_TRUE(changed.ok());
  ASSERT_EQ(changed->size(), 1u);
  EXPECT_EQ((*changed)[0].job.state(), pb::QUEUED);
  EXPECT_EQ((*changed)[0].job.crashes(), 0) << "progress resets the count";
  EXPECT_EQ(b_->Get("slow")->job.crashes(), 0);
  EXPECT_TRUE(b_->Claim(kLeaseMs)->has_value());
}

TEST_P(JobQueueContract, ADrainHandBackIsNoCrash) {
  Queue("j");
  JobRecord r = **a_->Claim(kLeaseMs);
  r.job.set_state(pb::QUEUED);
  ASSERT_TRUE(a_->Update(r).ok());
  auto again = b_->Claim(kLeaseMs);
  ASSERT_TRUE(again->has_value());
  EXPECT_EQ((*again)->job.crashes(), 0);
  EXPECT_EQ((*again)->job.replica(), "replica-b");
}

TEST_P(JobQueueContract, CancelRequestsReachTheLeaseHolder) {
  Queue("j");
  ASSERT_TRUE(a_->Claim(kLeaseMs)->has_value());
  int64_t seen = a_->WaitForChange(-1, std::chrono::milliseconds(0));
  ASSERT_TRUE(b_->RequestCancel("j").ok());
  EXPECT_NE(a_->WaitForChange(seen, std::chrono::seconds(5)), seen)
      << "no notification";
  auto checks = a_->Renew({{"j", 1}}, kLeaseMs);
  ASSERT_TRUE(checks.ok());
  ASSERT_EQ(checks->size(), 1u);
  EXPECT_TRUE((*checks)[0].held);
  EXPECT_TRUE((*checks)[0].cancel_requested);
}

TEST_P(JobQueueContract, EventSequencesContinueAcrossReplicas) {
  Queue("j");
  pb::JobEvent e;
  e.set_kind(pb::PROGRESS);
  ASSERT_TRUE(a_->AppendEvents({{"j", e}, {"j", e}}).ok());
  e.set_kind(pb::STATE);
  e.set_state(pb::SUCCEEDED);
  ASSERT_TRUE(b_->AppendEvents({{"j", e}}).ok());
  auto events = a_->Events("j", 0, 100);
  ASSERT_TRUE(events.ok());
  ASSERT_EQ(events->size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ((*events)[i].seq(), i + 1);
  EXPECT_EQ((*events)[2].state(), pb::SUCCEEDED);
  auto after = b_->Events("j", 2, 100);
  ASSERT_EQ(after->size(), 1u);
  EXPECT_EQ((*after)[0].seq(), 3);
}

TEST_P(JobQueueContract, EventsOfADeletedJobGoWithIt) {
  Queue("j");
  pb::JobEvent e;
  e.set_kind(pb::STATE);
  e.set_state(pb::QUEUED);
  ASSERT_TRUE(a_->AppendEvents({{"j", e}, {"ghost", e}}).ok());
  ASSERT_EQ(a_->Events("j", 0, 10)->size(), 1u);
  EXPECT_TRUE(a_->Events("ghost", 0, 10)->empty());
  ASSERT_TRUE(b_->Delete("j").ok());
  Queue("j");  // a new job of the same id starts its own sequence
  auto events = a_->Events("j", 0, 10);
  ASSERT_TRUE(events.ok());
  EXPECT_TRUE(events->empty());
}

TEST_P(JobQueueContract, AWriteWakesTheOtherInstancesWaiters) {
  const int64_t seen = a_->WaitForChange(-1, std::chrono::milliseconds(0));
  Queue("j");  // through a_
  const int64_t own = a_->WaitForChange(seen, std::chrono::seconds(5));
  EXPECT_NE(own, seen) << "no wake-up for its own write";
  const auto t0 = std::chrono::steady_clock::now();
  std::thread writer([this] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    ASSERT_TRUE(b_->RequestCancel("j").ok());
  });
  const int64_t after = a_->WaitForChange(own, std::chrono::seconds(20));
  writer.join();
  EXPECT_NE(after, own) << "no wake-up for another instance's write";
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(10));
}

TEST_P(JobQueueContract, OneWorkerServesTheWaitingTenantWhenARunEnds) {
  for (int i = 1; i <= 4; ++i) Queue("a" + std::to_string(i), "A");
  Queue("b1", "B");  // behind A's four
  EXPECT_EQ(ClaimId(a_.get()), "a1");
  Finish(a_.get(), "a1");
  // 0 running against 0: B was served less recently than A.
  EXPECT_EQ(ClaimId(a_.get()), "b1");
  Finish(a_.get(), "b1");
  EXPECT_EQ(ClaimId(a_.get()), "a2");
}

TEST_P(JobQueueContract, TheTenantWithFewerRunningJobsGoesFirst) {
  Queue("a1", "A");
  Queue("a2", "A");
  Queue("a3", "A");
  Queue("b1", "B");
  Queue("b2", "B");
  EXPECT_EQ(ClaimId(a_.get()), "a1");
  EXPECT_EQ(ClaimId(b_.get()), "b1");  // B has none running, A one
  EXPECT_EQ(ClaimId(a_.get()), "a2");  // one each: A served less recently
  EXPECT_EQ(ClaimId(b_.get()), "b2");  // A two, B one
  EXPECT_EQ(ClaimId(a_.get()), "a3");  // only A is left
  EXPECT_EQ(ClaimId(a_.get()), "");
}

TEST_P(JobQueueContract, OneReplicaNeverRunsTwoAttemptsOfAJobAsOne) {
  // One replica, two workers: the first attempt's lease expired and a
  // second worker of the same instance claimed the job again while the
  // first run goes on. Leases and commits are the attempt's own.
  Queue("j");
  auto first = a_->Claim(/*lease_ms=*/1);
  ASSERT_TRUE(first.ok() && first->has_value());
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_EQ(a_->RequeueExpired(Verdict(/*max_crashes=*/3))->size(), 1u);
  auto second = a_->Claim(kLeaseMs);
  ASSERT_TRUE(second.ok() && second->has_value());
  ASSERT_EQ((*second)->job.attempts(), 2);

  auto renewed = a_->Renew({{"j", 1}, {"j", 2}}, kLeaseMs);
  ASSERT_TRUE(renewed.ok()) << renewed.status().ToString();
  ASSERT_EQ(renewed->size(), 2u);
  EXPECT_FALSE((*renewed)[0].held) << "the first attempt's lease is gone";
  EXPECT_TRUE((*renewed)[1].held);
  JobRecord stale = **first;
  stale.job.set_state(pb::FAILED);
  EXPECT_EQ(a_->Update(stale).code(), StatusCode::kAborted);
  EXPECT_EQ(b_->Get("j")->job.state(), pb::RUNNING);
  JobRecord run = **second;
  run.job.set_state(pb::SUCCEEDED);
  ASSERT_TRUE(a_->Update(run).ok());
  EXPECT_EQ(b_->Get("j")->job.state(), pb::SUCCEEDED);
}

TEST_P(JobQueueContract, BeforeCommitRunsOnlyInsideAHeldLeaseAndRollsBack) {
  Queue("held");
  JobRecord run = **a_->Claim(kLeaseMs);
  run.job.set_state(pb::SUCCEEDED);
  Status refused = a_->Update(run, [] { return InternalError("disk full"); });
  EXPECT_EQ(refused.code(), StatusCode::kInternal);
  EXPECT_EQ(b_->Get("held")->job.state(), pb::RUNNING) << "not rolled back";

  // Taken over: the stale commit fails before its hook runs.
  JobRecord stale, requeued;
  ASSERT_NO_FATAL_FAILURE(ClaimAndLetTheLeaseExpire("j", &stale, &requeued));
  JobRecord taken = **b_->Claim(kLeaseMs);
  ASSERT_EQ(taken.job.id(), "j");
  int hooks = 0;
  const auto hook = [&] {
    ++hooks;
    return OkStatus();
  };
  stale.job.set_state(pb::SUCCEEDED);
  EXPECT_EQ(a_->Update(stale, hook).code(), StatusCode::kAborted);
  EXPECT_EQ(hooks, 0) << "ran without the lease";
  taken.job.set_state(pb::SUCCEEDED);
  EXPECT_TRUE(b_->Update(taken, hook).ok());
  EXPECT_EQ(hooks, 1);
  EXPECT_EQ(a_->Get("j")->job.state(), pb::SUCCEEDED);
}

TEST_P(JobQueueContract, AStaleAttemptThatEndsLastTouchesNoResults) {
  // Attempt 1 lost its lease; attempt 2 resumed from its checkpoint and
  // finished; then attempt 1's run ends too, results and all
  // (server/jobs/attempt_files.h, as Scheduler::Run drives it).
  const std::string data = root_ + "/data";
  const auto one = AttemptPathsFor(data, "j", 1);
  const auto two = AttemptPathsFor(data, "j", 2);
  JobRecord stale, requeued;
  ASSERT_NO_FATAL_FAILURE(ClaimAndLetTheLeaseExpire("j", &stale, &requeued));
  WriteText(PathsFor(data, "j").input + "/0.png", "photo");
  ASSERT_TRUE(server::PrepareAttempt(data, "j", 1).ok());
  WriteText(one.checkpoint, "step 10");
  JobRecord run = **b_->Claim(kLeaseMs);
  ASSERT_EQ(run.job.attempts(), 2);
  ASSERT_TRUE(server::PrepareAttempt(data, "j", 2).ok());
  EXPECT_EQ(ReadText(two.checkpoint), "step 10") << "did not resume";
  WriteText(one.checkpoint, "step 20");  // the stale run goes on
  EXPECT_EQ(ReadText(two.checkpoint), "step 10");

  WriteText(two.output + "/maps.png", "attempt 2");
  run.job.set_state(pb::SUCCEEDED);
  ASSERT_TRUE(b_->Update(run, [&] {
                  return server::PromoteOutput(data, "j", 2);
                }).ok());
  server::RemoveAttempts(data, "j");

  WriteText(one.output + "/maps.png", "attempt 1");
  stale.job.set_state(pb::SUCCEEDED);
  EXPECT_EQ(
      a_->Update(stale, [&] { return server::PromoteOutput(data, "j", 1); })
          .code(),
      StatusCode::kAborted);
  server::EndStaleAttempt(a_.get(), data, "j", 1);
  EXPECT_EQ(ReadText(PathsFor(data, "j").output + "/maps.png"), "attempt 2");
  EXPECT_FALSE(fs::exists(PathsFor(data, "j").attempts)) << "left over";
  EXPECT_TRUE(fs::exists(PathsFor(data, "j").input + "/0.png"));
}

TEST_P(JobQueueContract, AStaleAttemptKeepsItsFilesUntilANewerOneTookOver) {
  const std::string data = root_ + "/data";
  JobRecord stale, requeued;
  ASSERT_NO_FATAL_FAILURE(ClaimAndLetTheLeaseExpire("j", &stale, &requeued));
  WriteText(PathsFor(data, "j").input + "/0.png", "photo");
  ASSERT_TRUE(server::PrepareAttempt(data, "j", 1).ok());
  // Not claimed again yet: the next attempt resumes from these files.
  server::EndStaleAttempt(a_.get(), data, "j", 1);
  EXPECT_TRUE(fs::exists(AttemptPathsFor(data, "j", 1).progress));
  ASSERT_EQ(ClaimId(b_.get()), "j");
  ASSERT_TRUE(server::PrepareAttempt(data, "j", 2).ok());
  server::EndStaleAttempt(a_.get(), data, "j", 1);
  EXPECT_FALSE(fs::exists(AttemptPathsFor(data, "j", 1).dir));
  EXPECT_TRUE(fs::exists(AttemptPathsFor(data, "j", 2).progress));
  // Deleted through another replica: the stale run leaves nothing of it,
  // and a run that had yet to start makes no folder again.
  ASSERT_TRUE(b_->Delete("j").ok());
  server::EndStaleAttempt(a_.get(), data, "j", 1);
  EXPECT_FALSE(fs::exists(PathsFor(data, "j").dir));
  EXPECT_EQ(server::PrepareAttempt(data, "j", 3).code(), StatusCode::kNotFound);
  EXPECT_FALSE(fs::exists(PathsFor(data, "j").dir));
}

TEST_P(JobQueueContract, TheSweepRemovesOnlyWhatNoJobNeeds) {
  const std::string data = root_ + "/data";
  const auto old = fs::file_time_type::clock::now() - std::chrono::hours(2);
  WriteText(PathsFor(data, "ghost").input + "/0.png", "photo");
  fs::last_write_time(PathsFor(data, "ghost").dir, old);
  WriteText(PathsFor(data, "uploading").input + "/0.png", "photo");
  // Ended: its results stay, a stale run's late checkpoint goes.
  Queue("done");
  JobRecord done = **a_->Claim(kLeaseMs);
  done.job.set_state(pb::SUCCEEDED);
  ASSERT_TRUE(a_->Update(done).ok());
  WriteText(PathsFor(data, "done").output + "/dif.png", "maps");
  WriteText(AttemptPathsFor(data, "done", 1).checkpoint, "late");
  // Running as attempt 2, which has started: attempt 1 is superseded; an
  // attempt 3 claimed since the sweep read the row stays.
  JobRecord stale, requeued;
  ASSERT_NO_FATAL_FAILURE(ClaimAndLetTheLeaseExpire("live", &stale, &requeued));
  WriteText(PathsFor(data, "live").input + "/0.png", "photo");
  ASSERT_TRUE(server::PrepareAttempt(data, "live", 1).ok());
  ASSERT_EQ(ClaimId(b_.get()), "live");
  ASSERT_TRUE(server::PrepareAttempt(data, "live", 2).ok());
  ASSERT_TRUE(fs::create_directories(AttemptPathsFor(data, "live", 3).dir));

  const server::SweepCounts swept =
      server::SweepOrphans(b_.get(), data, std::chrono::minutes(10));
  EXPECT_EQ(swept.job_folders, 1);
  EXPECT_EQ(swept.attempt_folders, 2);
  EXPECT_FALSE(fs::exists(PathsFor(data, "ghost").dir));
  EXPECT_TRUE(fs::exists(PathsFor(data, "uploading").input)) << "too young";
  EXPECT_EQ(ReadText(PathsFor(data, "done").output + "/dif.png"), "maps");
  EXPECT_FALSE(fs::exists(PathsFor(data, "done").attempts));
  EXPECT_FALSE(fs::exists(AttemptPathsFor(data, "live", 1).dir));
  EXPECT_TRUE(fs::exists(AttemptPathsFor(data, "live", 2).progress));
  EXPECT_TRUE(fs::exists(AttemptPathsFor(data, "live", 3).dir));
}

INSTANTIATE_TEST_SUITE_P(BothStores, JobQueueContract,
                         ::testing::Values("sqlite", "postgresql"));

// PostgreSQL alone: the embedded store's file lock already excludes a
// second server (SqliteJobStore::RegisterReplica), and its one connection
// is the file's single writer anyway.
class PgStore : public ::testing::Test {
 protected:
  void SetUp() override {
    MG_REQUIRE_POSTGRES(pg_);
    url_ = pg_->NewDatabase();
  }
  std::unique_ptr<server::PgJobStore> OpenStore(const std::string& replica) {
    auto s = server::PgJobStore::Open(url_, replica);
    EXPECT_TRUE(s.ok()) << s.status().ToString();
    return s.ok() ? std::move(s).value() : nullptr;
  }
  std::unique_ptr<PostgresServer> pg_;
  std::string url_;
};

TEST_F(PgStore, ALiveReplicaNameIsRefused) {
  auto a = OpenStore("replica-a");
  ASSERT_TRUE(a);
  ASSERT_TRUE(a->RegisterReplica(kLeaseMs).ok());
  auto twin = OpenStore("replica-a");
  ASSERT_TRUE(twin);
  Status s = twin->RegisterReplica(kLeaseMs);
  EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("replica-a"), std::string::npos) << s.message();
  ASSERT_TRUE(a->RetireReplica().ok());
  EXPECT_TRUE(twin->RegisterReplica(kLeaseMs).ok());
}

TEST_F(PgStore, TenantCountersStayExactThroughEveryChange) {
  // Admission reads per-tenant counter rows (migration 3), kept by a
  // trigger: after each kind of change they match a count of the jobs.
  auto a = OpenStore("replica-a");
  auto b = OpenStore("replica-b");
  auto db = server::PgConnection::Open(url_);
  ASSERT_TRUE(a && b && db.ok());
  const auto mismatches = [&] {
    auto rows = (*db)->Exec(
        "SELECT (SELECT COUNT(*) FROM tenant_counts c LEFT JOIN (SELECT "
        "tenant, COUNT(*) FILTER (WHERE state = 1) AS q, COUNT(*) FILTER "
        "(WHERE state IN (1, 2)) AS n, SUM(stored_bytes) AS b FROM jobs GROUP "
        "BY tenant) j USING (tenant) WHERE c.queued <> COALESCE(j.q, 0) OR "
        "c.active <> COALESCE(j.n, 0) OR c.stored_bytes <> COALESCE(j.b, 0)) "
        "+ (SELECT COUNT(*) FROM jobs WHERE tenant NOT IN (SELECT tenant FROM "
        "tenant_counts))");
    EXPECT_TRUE(rows.ok()) << rows.status().ToString();
    return rows.ok() ? rows->Int(0, 0) : -1;
  };
  const auto queue = [&](const std::string& id, const std::string& tenant) {
    JobRecord r;
    r.job.set_id(id);
    r.job.set_state(pb::QUEUED);
    r.tenant = tenant;
    r.stored_bytes = 100;
    auto admitted = a->InsertAdmitted(&r, {});
    ASSERT_TRUE(admitted.ok()) << admitted.status().ToString();
  };
  for (const char* id : {"a1", "a2", "a3"}) queue(id, "A");
  queue("b1", "B");
  EXPECT_EQ(mismatches(), 0) << "after inserts";
  JobRecord run = **a->Claim(kLeaseMs);
  run.job.set_state(pb::SUCCEEDED);
  run.stored_bytes = 900;
  ASSERT_TRUE(a->Update(run).ok());
  EXPECT_EQ(mismatches(), 0) << "after a claim and a commit with results";
  ASSERT_TRUE(b->Claim(/*lease_ms=*/1)->has_value());
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_EQ(a->RequeueExpired([](JobRecord*) { return false; })->size(), 1u);
  EXPECT_EQ(mismatches(), 0) << "after a requeue";
  JobRecord queued = *a->Get("a3");
  queued.job.set_state(pb::CANCELLED);
  ASSERT_TRUE(b->Update(queued).ok());
  ASSERT_TRUE(b->Delete("a2").ok());
  EXPECT_EQ(mismatches(), 0) << "after a cancel and a delete";

  // A has no active job left (a1 done, a2 gone, a3 cancelled; the claim
  // that expired was B's) and 1000 bytes: read from the counters.
  server::StoreQuotas limits;
  limits.tenant_max_active = 1;
  limits.tenant_max_bytes = 1200;
  JobRecord fits;
  fits.job.set_id("a4");
  fits.job.set_state(pb::QUEUED);
  fits.tenant = "A";
  fits.stored_bytes = 200;
  EXPECT_TRUE(a->InsertAdmitted(&fits, limits).ok());
  JobRecord over = fits;
  over.job.set_id("a5");
  over.stored_bytes = 0;
  EXPECT_EQ(server::DetailOf(a->InsertAdmitted(&over, limits).status()).reason,
            server::Reason::kTenantQuota);
  over.job.set_state(pb::SUCCEEDED);  // a cache hit: its bytes alone count
  over.stored_bytes = 1;
  EXPECT_EQ(server::DetailOf(a->InsertAdmitted(&over, limits).status()).reason,
            server::Reason::kTenantStorageQuota);
  EXPECT_EQ(*a->StoredBytes("A"), 1200);
}

TEST_F(PgStore, QuotasHoldForSubmitsRacingThroughReplicas) {
  std::vector<std::unique_ptr<server::PgJobStore>> replicas;
  for (const char* name : {"replica-a", "replica-b", "replica-c"}) {
    replicas.push_back(OpenStore(name));
    ASSERT_TRUE(replicas.back());
  }
  server::StoreQuotas limits;
  limits.queue_limit = 5;
  limits.tenant_max_active = 3;
  std::atomic<int> committed{0}, refused{0};
  std::map<std::string, std::atomic<int>> per_tenant;
  per_tenant["alice"] = 0;
  per_tenant["bob"] = 0;
  std::atomic<bool> go{false};
  std::vector<std::thread> threads;
  for (int i = 0; i < 18; ++i) {
    threads.emplace_back([&, i] {
      while (!go) std::this_thread::yield();
      JobRecord r;
      r.job.set_id("job" + std::to_string(i));
      r.job.set_state(pb::QUEUED);
      r.tenant = i % 2 ? "alice" : "bob";
      auto got = replicas[i % 3]->InsertAdmitted(&r, limits);
      if (got.ok()) {
        ++committed;
        ++per_tenant[r.tenant];
      } else if (got.status().code() == StatusCode::kResourceExhausted) {
        ++refused;
      }
    });
  }
  go = true;
  for (auto& t : threads) t.join();
  EXPECT_EQ(committed, 5);
  EXPECT_EQ(refused, 13);
  EXPECT_LE(per_tenant["alice"], 3);
  EXPECT_LE(per_tenant["bob"], 3);
  auto counts = replicas[0]->CountByState("");
  ASSERT_TRUE(counts.ok());
  EXPECT_EQ((*counts)[pb::QUEUED], 5);
}

TEST_F(PgStore, ACallInProgressHoldsUpNoOther) {
  // The store's calls share a pool of connections (server/store/pg_pool.h):
  // a commit that waits (promoting a large result to a slow disk) holds
  // one connection, not every call of the replica.
  auto a = OpenStore("replica-a");
  ASSERT_TRUE(a);
  for (const char* id : {"slow", "other"}) {
    JobRecord r;
    r.job.set_id(id);
    r.job.set_state(pb::QUEUED);
    r.tenant = "t";
    ASSERT_TRUE(a->Insert(&r).ok());
  }
  JobRecord run = **a->Claim(kLeaseMs);
  ASSERT_EQ(run.job.id(), "slow");
  run.job.set_state(pb::SUCCEEDED);
  std::atomic<bool> waiting{false}, answered{false}, answered_in_time{false};
  std::thread commit([&] {
    EXPECT_TRUE(a->Update(run, [&] {
                   waiting = true;
                   const auto give_up = std::chrono::steady_clock::now() +
                                        std::chrono::seconds(10);
                   while (!answered &&
                          std::chrono::steady_clock::now() < give_up) {
                     std::this_thread::sleep_for(std::chrono::milliseconds(10));
                   }
                   answered_in_time = answered.load();
                   return OkStatus();
                 }).ok());
  });
  while (!waiting) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(a->Get("other")->job.state(), pb::QUEUED);
  EXPECT_TRUE(a->Ping().ok());
  answered = true;
  commit.join();
  EXPECT_TRUE(answered_in_time) << "the other calls waited for the commit";
  EXPECT_EQ(a->Get("slow")->job.state(), pb::SUCCEEDED);
}

}  // namespace
}  // namespace mg::testing
