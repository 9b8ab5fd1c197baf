// Fair shares between tenants (issue 24): with one worker, a tenant's
// small job queued behind another tenant's long ones runs as soon as the
// running job ends, on the embedded store and on PostgreSQL.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/service/harness.h"
#include "tests/service/postgres_server.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

class FairClaims : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    root_ = MakeTempDir("mg-fair-");
    WriteSyntheticCapture(root_ + "/capture", 3, 32);
    files_ = ReadFolder(root_ + "/capture");
    std::ofstream(root_ + "/tokens") << "alice-token alice\n"
                                        "bob-token bob\n";
    std::vector<std::string> args = {"--tokens", root_ + "/tokens", "--workers",
                                     "1"};
    if (GetParam() == "postgresql") {
      MG_REQUIRE_POSTGRES(pg_);
      args.insert(args.end(), {"--store", pg_->NewDatabase()});
    }
    server_ = std::make_unique<ServerProcess>(root_ + "/data", args);
    ASSERT_TRUE(server_->Start()) << server_->log_path();
    stub_ = server_->Stub();
  }
  void TearDown() override {
    server_.reset();
    pg_.reset();
    RemoveTree(root_);
  }
  pb::Job Submit(int iterations, const std::string& token) {
    pb::SubmitHeader header;
    *header.mutable_options() = PerPixel(iterations, 32);
    pb::Job job;
    EXPECT_TRUE(SubmitFiles(stub_.get(), header, files_, &job, token).ok());
    return job;
  }
  void Cancel(const std::string& id, const std::string& token) {
    auto ctx = Context(token);
    pb::CancelJobRequest req;
    req.set_id(id);
    pb::Job job;
    ASSERT_TRUE(stub_->CancelJob(ctx.get(), req, &job).ok());
  }
  pb::JobState StateOf(const std::string& id, const std::string& token) {
    auto ctx = Context(token);
    pb::GetJobRequest req;
    req.set_id(id);
    pb::Job job;
    EXPECT_TRUE(stub_->GetJob(ctx.get(), req, &job).ok());
    return job.state();
  }

  std::string root_;
  std::map<std::string, std::string> files_;
  std::unique_ptr<PostgresServer> pg_;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<pb::MaterialGan::Stub> stub_;
};

TEST_P(FairClaims, ASmallJobBehindAnotherTenantsLongOnesRunsNext) {
  // Four runs that would take hours; in a FIFO queue they hold bob back.
  std::vector<pb::Job> long_jobs;
  for (int i = 0; i < 4; ++i)
    long_jobs.push_back(Submit(1000000, "alice-token"));
  ASSERT_TRUE(WaitForState(stub_.get(), long_jobs[0].id(), pb::RUNNING, 120,
                           nullptr, "alice-token"))
      << server_->log_path();
  const pb::Job small = Submit(2, "bob-token");
  ASSERT_NO_FATAL_FAILURE(Cancel(long_jobs[0].id(), "alice-token"));
  pb::Job last;
  EXPECT_TRUE(WaitForState(stub_.get(), small.id(), pb::SUCCEEDED, 120, &last,
                           "bob-token"))
      << "bob's job is " << pb::JobState_Name(last.state()) << "; see "
      << server_->log_path();
  // Then alice's next job has the worker, the others wait.
  EXPECT_TRUE(WaitForState(stub_.get(), long_jobs[1].id(), pb::RUNNING, 120,
                           nullptr, "alice-token"));
  EXPECT_EQ(StateOf(long_jobs[2].id(), "alice-token"), pb::QUEUED);
  for (const pb::Job& j : long_jobs) Cancel(j.id(), "alice-token");
}

INSTANTIATE_TEST_SUITE_P(BothStores, FairClaims,
                         ::testing::Values("sqlite", "postgresql"));

}  // namespace
}  // namespace mg::testing
