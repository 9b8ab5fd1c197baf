// Many mgserver replicas on one PostgreSQL store and one data folder: any
// replica serves any job, a killed replica's job finishes on another, a
// cancel crosses replicas, no job runs twice, and a database restart loses
// no accepted job.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "tests/service/harness.h"
#include "tests/service/postgres_server.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

constexpr int kSize = 32;
constexpr int kQuick = 5;            // iterations: done in well under 1 s
constexpr int kEndless = 1'000'000;  // running until cancelled or killed
constexpr char kLeaseSeconds[] = "2";

class Replicas : public ::testing::Test {
 protected:
  void SetUp() override {
    MG_REQUIRE_POSTGRES(pg_);
    url_ = pg_->NewDatabase();
    root_ = MakeTempDir("mg-replicas-");
    WriteSyntheticCapture(root_ + "/capture", 3, kSize);
    files_ = ReadFolder(root_ + "/capture");
  }
  void TearDown() override {
    servers_.clear();
    pg_.reset();
    RemoveTree(root_);
  }
  // `lease_seconds` empty: the server's default lease (30 s).
  ServerProcess* StartReplica(
      const std::string& name,
      const std::string& lease_seconds = kLeaseSeconds) {
    std::vector<std::string> args = {"--store", url_,        "--replica",
                                     name,      "--workers", "1"};
    if (!lease_seconds.empty()) {
      args.insert(args.end(), {"--lease-seconds", lease_seconds});
    }
    servers_.push_back(std::make_unique<ServerProcess>(
        root_ + "/data", args, root_ + "/" + name + ".log"));
    ServerProcess* s = servers_.back().get();
    EXPECT_TRUE(s->Start()) << "see " << s->log_path();
    return s;
  }
  pb::Job Submit(ServerProcess* via, int iterations, int seed,
                 int size = kSize) {
    pb::SubmitHeader header;
    *header.mutable_options() = PerPixel(iterations, size);
    header.mutable_options()->set_seed(seed);
    pb::Job job;
    grpc::Status s = SubmitFiles(via->Stub().get(), header, files_, &job);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return job;
  }
  ClientResult Client(ServerProcess* via, std::vector<std::string> args) {
    args.insert(args.begin(), {"--server", via->address()});
    return RunClient(args);
  }
  // Replicas a and b at the default lease (a cancel or a delete travels by
  // notification, not by a renewal every 10 s) and an endless *job running
  // on *runner; *other is the replica not running it.
  void RunEndlessOnOneOfTwo(pb::Job* job, ServerProcess** runner,
                            ServerProcess** other) {
    ServerProcess* a = StartReplica("a", "");
    StartReplica("b", "");
    *job = Submit(a, kEndless, 1);
    pb::Job running;
    ASSERT_TRUE(
        WaitForState(a->Stub().get(), job->id(), pb::RUNNING, 30, &running));
    if (runner != nullptr) *runner = ByName(running.replica());
    *other = ByName(running.replica() == "a" ? "b" : "a");
    ASSERT_NE(*other, nullptr);
    ASSERT_TRUE(runner == nullptr || *runner != nullptr);
  }
  // The replica (of servers_) whose name is `name`.
  ServerProcess* ByName(const std::string& name) {
    for (auto& s : servers_) {
      if (s->log_path() == root_ + "/" + name + ".log") return s.get();
    }
    return nullptr;
  }

  std::unique_ptr<PostgresServer> pg_;
  std::string url_, root_;
  std::map<std::string, std::string> files_;
  std::vector<std::unique_ptr<ServerProcess>> servers_;
};

TEST_F(Replicas, AnyReplicaServesAnyJobThroughMgclient) {
  ServerProcess* a = StartReplica("a");
  ServerProcess* b = StartReplica("b");
  ClientResult submitted =
      Client(a, {"--json", "submit", root_ + "/capture", "--method", "perpixel",
                 "--iterations", "40", "--resolution", std::to_string(kSize)});
  ASSERT_EQ(submitted.exit_code, 0) << submitted.err;
  const std::string id =
      nlohmann::json::parse(submitted.out.substr(0, submitted.out.find('\n')))
          .at("id");

  ClientResult watched = Client(b, {"watch", id});
  EXPECT_EQ(watched.exit_code, 0) << watched.err;
  EXPECT_NE(watched.out.find("optimise"), std::string::npos) << watched.out;
  ClientResult got = Client(b, {"--json", "get", id});
  ASSERT_EQ(got.exit_code, 0) << got.err;
  EXPECT_EQ(nlohmann::json::parse(got.out).at("state"), "SUCCEEDED");

  ClientResult listed = Client(b, {"--json", "list"});
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  EXPECT_NE(listed.out.find(id), std::string::npos) << listed.out;
  ClientResult downloaded = Client(b, {"download", id, root_ + "/out"});
  ASSERT_EQ(downloaded.exit_code, 0) << downloaded.err;
  EXPECT_TRUE(fs::exists(root_ + "/out/dif.png"));

  ClientResult deleted = Client(b, {"delete", id});
  EXPECT_EQ(deleted.exit_code, 0) << deleted.err;
  EXPECT_NE(Client(a, {"get", id}).exit_code, 0) << "deleted job still there";
}

TEST_F(Replicas, AKilledReplicasJobFinishesOnAnother) {
  ServerProcess* a = StartReplica("a");
  StartReplica("b");
  // 128^2 steps take milliseconds: a run of a few seconds, checkpointed.
  WriteSyntheticCapture(root_ + "/large", 3, 128);
  files_ = ReadFolder(root_ + "/large");
  pb::Job job = Submit(a, 1500, 1, 128);
  auto stub = a->Stub();
  pb::Job running;
  ASSERT_TRUE(WaitForState(stub.get(), job.id(), pb::RUNNING, 30, &running));
  const std::string victim = running.replica();
  ASSERT_TRUE(victim == "a" || victim == "b") << victim;
  const std::string survivor = victim == "a" ? "b" : "a";
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  ByName(victim)->Kill9();

  auto other = ByName(survivor)->Stub();
  pb::Job done;
  ASSERT_TRUE(WaitForState(other.get(), job.id(), pb::SUCCEEDED, 180, &done))
      << pb::JobState_Name(done.state()) << " " << done.error() << "; see "
      << ByName(survivor)->log_path();
  EXPECT_EQ(done.replica(), survivor);
  EXPECT_EQ(done.attempts(), 2);
  // The killed run got past decoding: a death after progress is no crash.
  EXPECT_EQ(done.crashes(), 0);

  // One numbered story across both runs: strictly increasing, ending once.
  auto ctx = Context();
  pb::WatchJobRequest req;
  req.set_id(job.id());
  auto reader = other->WatchJob(ctx.get(), req);
  pb::JobEvent e;
  int64_t last = 0;
  int runs = 0;
  while (reader->Read(&e)) {
    EXPECT_GT(e.seq(), last);
    last = e.seq();
    if (e.kind() == pb::STATE && e.state() == pb::RUNNING) ++runs;
  }
  EXPECT_EQ(runs, 2);
  ClientResult downloaded =
      Client(ByName(survivor), {"download", job.id(), root_ + "/out"});
  EXPECT_EQ(downloaded.exit_code, 0) << downloaded.err;
}

TEST_F(Replicas, ACrashLoopIsQuarantinedWhenItsLeaseExpires) {
  // As RunHardening.CrashLoopIsQuarantinedAtStartUp on the embedded store:
  // the job kills its server right after decoding, every run, so runs 2
  // and 3 die without advancing. Each run is a new replica; the next one
  // takes the expired lease over.
  auto replica = [&](const std::string& name) {
    return std::make_unique<ServerProcess>(
        root_ + "/data",
        std::vector<std::string>{"--store", url_, "--replica", name,
                                 "--lease-seconds", kLeaseSeconds, "--workers",
                                 "1", "--max-crashes", "2"},
        root_ + "/" + name + ".log");
  };
  std::string id;
  {
    ScopedFault fault("sigkill");
    for (int run = 1; run <= 3; ++run) {
      auto server = replica("r" + std::to_string(run));
      if (run == 1) {
        ASSERT_TRUE(server->Start()) << server->log_path();
        id = Submit(server.get(), kEndless, 1).id();
      } else {
        server->Start();  // it may claim the job and die before it serves
      }
      ASSERT_TRUE(server->DiesWithin(60)) << "run " << run;
    }
  }
  auto survivor = replica("last");
  ASSERT_TRUE(survivor->Start()) << survivor->log_path();
  auto stub = survivor->Stub();
  pb::Job job;
  ASSERT_TRUE(WaitForState(stub.get(), id, pb::FAILED, 30, &job))
      << pb::JobState_Name(job.state()) << "; see " << survivor->log_path();
  EXPECT_EQ(job.error_code(), pb::JOB_ERROR_CRASH_LOOP);
  EXPECT_EQ(job.crashes(), 2);
  EXPECT_NE(job.error().find("crashed the server 2 times"), std::string::npos)
      << job.error();
  EXPECT_EQ(job.attempts(), 3) << "quarantined, yet it ran again";
}

TEST_F(Replicas, GracefulHandBacksNeverCount) {
  std::string id;
  for (int run = 1; run <= 3; ++run) {
    const std::string name = "r" + std::to_string(run);
    ServerProcess server(root_ + "/data",
                         {"--store", url_, "--replica", name, "--lease-seconds",
                          kLeaseSeconds, "--workers", "1", "--max-crashes", "1",
                          "--checkpoint-seconds", "3600"},
                         root_ + "/" + name + ".log");
    ASSERT_TRUE(server.Start()) << server.log_path();
    if (id.empty()) id = Submit(&server, kEndless, 1).id();
    pb::Job last;
    ASSERT_TRUE(WaitForState(server.Stub().get(), id, pb::RUNNING, 30, &last) &&
                last.replica() == name)
        << "run " << run << ": " << pb::JobState_Name(last.state()) << " "
        << last.error();
    EXPECT_EQ(last.crashes(), 0) << "run " << run;
    EXPECT_EQ(last.attempts(), run);
    EXPECT_EQ(server.Terminate(), 0);
  }
}

TEST_F(Replicas, ACancelThroughOneReplicaStopsTheRunOnAnother) {
  pb::Job job;
  ServerProcess* other = nullptr;
  ASSERT_NO_FATAL_FAILURE(RunEndlessOnOneOfTwo(&job, nullptr, &other));
  auto watch_ctx = Context();
  pb::WatchJobRequest req;
  req.set_id(job.id());
  auto reader = other->Stub()->WatchJob(watch_ctx.get(), req);

  auto t0 = std::chrono::steady_clock::now();
  ClientResult cancelled = Client(other, {"cancel", job.id()});
  ASSERT_EQ(cancelled.exit_code, 0) << cancelled.err;
  pb::Job last;
  EXPECT_TRUE(
      WaitForState(other->Stub().get(), job.id(), pb::CANCELLED, 10, &last))
      << pb::JobState_Name(last.state());
  double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  // The run stops at its next step once the notification arrives. The
  // margin: mgclient's start and connection (under 1 s on a loaded 2-core
  // machine) and GetJob's polling; a renewal-paced cancel would take 10 s.
  EXPECT_LT(seconds, 5.0);
  // The watcher on the other replica sees the end.
  pb::JobEvent e;
  pb::JobState final_state = pb::JOB_STATE_UNSPECIFIED;
  while (reader->Read(&e)) {
    if (e.kind() == pb::STATE) final_state = e.state();
  }
  EXPECT_EQ(final_state, pb::CANCELLED);
}

TEST_F(Replicas, ADeleteThroughOneReplicaStopsTheRunOnAnotherAndLeavesNothing) {
  pb::Job job;
  ServerProcess *runner = nullptr, *other = nullptr;
  ASSERT_NO_FATAL_FAILURE(RunEndlessOnOneOfTwo(&job, &runner, &other));
  const auto t0 = std::chrono::steady_clock::now();
  ClientResult deleted = Client(other, {"delete", job.id()});
  ASSERT_EQ(deleted.exit_code, 0) << deleted.err;
  // The renewal finds the lease gone, or the run's next write finds its
  // folder gone and its outcome finds no job to commit to.
  const auto stopped = [&] {
    const std::string log = Slurp(runner->log_path());
    return log.find("lease lost: stopping the run") != std::string::npos ||
           log.find("cannot record outcome") != std::string::npos;
  };
  while (!stopped() &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(8)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // The margin as for a cancel; a renewal-paced stop would take 10 s.
  EXPECT_TRUE(stopped()) << runner->log_path();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5));
  // A run that stopped has let go of its folder (EndStaleAttempt).
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  EXPECT_FALSE(fs::exists(root_ + "/data/jobs/" + job.id()));
}

TEST_F(Replicas, ThreeReplicasRunEveryJobExactlyOnce) {
  std::vector<ServerProcess*> replicas = {StartReplica("a"), StartReplica("b"),
                                          StartReplica("c")};
  std::vector<std::string> ids;
  for (int i = 0; i < 12; ++i) {
    ids.push_back(Submit(replicas[i % 3], kQuick, i + 1).id());
  }
  std::set<std::string> ran_on;
  for (const std::string& id : ids) {
    pb::Job done;
    ASSERT_TRUE(
        WaitForState(replicas[0]->Stub().get(), id, pb::SUCCEEDED, 60, &done))
        << id << " " << pb::JobState_Name(done.state());
    EXPECT_EQ(done.attempts(), 1) << id;
    ran_on.insert(done.replica());
  }
  EXPECT_GE(ran_on.size(), 2u) << "one replica ran everything";
}

TEST_F(Replicas, ADatabaseRestartLosesNoAcceptedJob) {
  ServerProcess* a = StartReplica("a");
  ServerProcess* b = StartReplica("b");
  std::vector<std::string> ids;
  for (int i = 0; i < 6; ++i) ids.push_back(Submit(i % 2 ? a : b, 60, i).id());
  ASSERT_TRUE(pg_->Restart());
  for (int i = 0; i < 4; ++i) {
    // Submissions right after the restart reconnect (one may race it).
    pb::SubmitHeader header;
    *header.mutable_options() = PerPixel(kQuick, kSize);
    header.mutable_options()->set_seed(100 + i);
    pb::Job job;
    grpc::Status s;
    for (int attempt = 0; attempt < 3; ++attempt) {
      s = SubmitFiles((i % 2 ? a : b)->Stub().get(), header, files_, &job);
      if (s.ok()) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
    ASSERT_TRUE(s.ok()) << s.error_message();
    ids.push_back(job.id());
  }
  for (const std::string& id : ids) {
    pb::Job done;
    EXPECT_TRUE(WaitForState(a->Stub().get(), id, pb::SUCCEEDED, 90, &done))
        << id << " " << pb::JobState_Name(done.state()) << " " << done.error()
        << "; see " << a->log_path();
  }
}

}  // namespace
}  // namespace mg::testing
