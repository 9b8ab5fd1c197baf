// Bearer tokens: each token is a tenant; tenants never see or act on each
// other's jobs; unknown or missing tokens are UNAUTHENTICATED.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "tests/service/harness.h"
#include "tests/service/job_results.h"
#include "tests/service/reason_matcher.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

// Another tenant's job is answered as if it did not exist.
bool Refused(const grpc::Status& s) {
  return s.error_code() == grpc::StatusCode::NOT_FOUND &&
         ReasonOf(s) == "NOT_FOUND";
}

TEST(Tenants, IsolationAndAuthentication) {
  const std::string root = MakeTempDir("mg-tenant-");
  WriteSyntheticCapture(root + "/capture", 3, 32);
  std::ofstream(root + "/tokens") << "# token tenant\n"
                                     "alice-token alice\n"
                                     "bob-token bob\n";
  ServerProcess server(root + "/data", {"--tokens", root + "/tokens"});
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();

  pb::SubmitHeader header;
  *header.mutable_options() = PerPixel(5, 32);
  pb::Job job;
  auto files = ReadFolder(root + "/capture");
  EXPECT_THAT(SubmitFiles(stub.get(), header, files, &job),
              IsRefusal(grpc::StatusCode::UNAUTHENTICATED, "UNAUTHENTICATED"));
  EXPECT_THAT(SubmitFiles(stub.get(), header, files, &job, "wrong"),
              IsRefusal(grpc::StatusCode::UNAUTHENTICATED, "UNAUTHENTICATED"));
  ASSERT_TRUE(SubmitFiles(stub.get(), header, files, &job, "alice-token").ok());

  {
    auto ctx = Context("bob-token");
    pb::GetJobRequest req;
    req.set_id(job.id());
    pb::Job seen;
    EXPECT_THAT(stub->GetJob(ctx.get(), req, &seen),
                IsRefusal(grpc::StatusCode::NOT_FOUND, "NOT_FOUND"));
  }
  {
    auto ctx = Context("bob-token");
    pb::CancelJobRequest req;
    req.set_id(job.id());
    pb::Job seen;
    EXPECT_THAT(stub->CancelJob(ctx.get(), req, &seen),
                IsRefusal(grpc::StatusCode::NOT_FOUND, "NOT_FOUND"));
  }
  {
    auto ctx = Context("bob-token");
    pb::ListJobsResponse list;
    ASSERT_TRUE(stub->ListJobs(ctx.get(), {}, &list).ok());
    EXPECT_EQ(list.jobs_size(), 0);
  }
  {
    auto ctx = Context("alice-token");
    pb::ListJobsResponse list;
    ASSERT_TRUE(stub->ListJobs(ctx.get(), {}, &list).ok());
    ASSERT_EQ(list.jobs_size(), 1);
    EXPECT_EQ(list.jobs(0).id(), job.id());
  }
  // The client reads the token from MG_TOKEN; another tenant's job is one
  // it cannot find (exit 6), as if it did not exist.
  ClientResult bob = RunClient({"--server", server.address(), "get", job.id()},
                               {{"MG_TOKEN", "bob-token"}});
  EXPECT_EQ(bob.exit_code, 6) << bob.err;
  ClientResult alice = RunClient({"--server", server.address(), "--token",
                                  "alice-token", "get", job.id()});
  EXPECT_EQ(alice.exit_code, 0) << alice.err;

  // Bob cannot watch, download or delete Alice's finished job.
  ASSERT_TRUE(WaitForState(stub.get(), job.id(), pb::SUCCEEDED, 60, nullptr,
                           "alice-token"));
  grpc::Status watched;
  EXPECT_TRUE(WatchAll(stub.get(), job.id(), &watched, "bob-token").empty());
  EXPECT_TRUE(Refused(watched)) << watched.error_message();
  std::map<std::string, std::string> stolen;
  grpc::Status downloaded =
      DownloadAll(stub.get(), job.id(), &stolen, "bob-token");
  EXPECT_TRUE(Refused(downloaded)) << downloaded.error_message();
  EXPECT_TRUE(stolen.empty()) << stolen.size() << " files leaked";
  {
    auto ctx = Context("bob-token");
    pb::DeleteJobRequest req;
    req.set_id(job.id());
    pb::DeleteJobResponse reply;
    EXPECT_TRUE(Refused(stub->DeleteJob(ctx.get(), req, &reply)));
  }
  ClientResult bob_delete = RunClient({"--server", server.address(), "--token",
                                       "bob-token", "delete", job.id()});
  EXPECT_EQ(bob_delete.exit_code, 6) << bob_delete.err;
  // Alice's job is intact: its events and files whole.
  EXPECT_TRUE(fs::exists(fs::path(root) / "data" / "jobs" / job.id()));
  grpc::Status own;
  const auto events = WatchAll(stub.get(), job.id(), &own, "alice-token");
  EXPECT_TRUE(own.ok()) << own.error_message();
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().state(), pb::SUCCEEDED);
  std::map<std::string, std::string> mine;
  EXPECT_TRUE(DownloadAll(stub.get(), job.id(), &mine, "alice-token").ok());
  EXPECT_TRUE(mine.count("maps.f32"));

  // Bob deleting his data leaves Alice's job alone.
  ClientResult purge = RunClient({"--server", server.address(), "--token",
                                  "bob-token", "delete-all", "--yes"});
  EXPECT_EQ(purge.exit_code, 0) << purge.err;
  EXPECT_TRUE(WaitForState(stub.get(), job.id(), pb::SUCCEEDED, 60, nullptr,
                           "alice-token"));
  RemoveTree(root);
}

pb::ServerInfo InfoFor(pb::MaterialGan::Stub* stub, const std::string& token) {
  auto ctx = Context(token);
  pb::ServerInfo info;
  grpc::Status s = stub->GetServerInfo(ctx.get(), {}, &info);
  EXPECT_TRUE(s.ok()) << s.error_message();
  return info;
}

TEST(Tenants, ServerInfoShowsTheCallersQuotaAndWhatItHolds) {
  const std::string root = MakeTempDir("mg-tenant-");
  WriteSyntheticCapture(root + "/capture", 3, 32);
  std::ofstream(root + "/tokens") << "alice-token alice\nbob-token bob\n";
  ServerProcess server(
      root + "/data",
      {"--tokens", root + "/tokens", "--tenant-max-queued", "5",
       "--tenant-max-bytes", "100000000", "--tenant-max-uploads", "3",
       "--tenant-max-watchers", "7", "--job-max-watchers", "4", "--queue-limit",
       "9", "--max-uploads", "11", "--workers", "1"});
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  pb::SubmitHeader header;
  *header.mutable_options() = PerPixel(1'000'000, 32);  // runs until cancelled
  pb::Job running;
  ASSERT_TRUE(SubmitFiles(stub.get(), header, ReadFolder(root + "/capture"),
                          &running, "alice-token")
                  .ok());
  ASSERT_TRUE(WaitForState(stub.get(), running.id(), pb::RUNNING, 60, nullptr,
                           "alice-token"));

  const pb::ServerInfo alice = InfoFor(stub.get(), "alice-token");
  EXPECT_EQ(alice.quota().tenant(), "alice");
  EXPECT_EQ(alice.quota().max_active_jobs(), 5);
  EXPECT_EQ(alice.quota().active_jobs(), 1);
  EXPECT_EQ(alice.quota().max_stored_bytes(), 100000000);
  EXPECT_GT(alice.quota().stored_bytes(), 0);  // the upload is kept
  EXPECT_EQ(alice.quota().max_uploads(), 3);
  EXPECT_EQ(alice.quota().max_watchers(), 7);
  EXPECT_EQ(alice.quota().max_watchers_per_job(), 4);
  EXPECT_EQ(alice.queue().max_queued_jobs(), 9);
  EXPECT_EQ(alice.queue().max_uploads(), 11);
  EXPECT_EQ(alice.queue().workers(), 1);
  const pb::ServerInfo bob = InfoFor(stub.get(), "bob-token");
  EXPECT_EQ(bob.quota().tenant(), "bob");
  EXPECT_EQ(bob.quota().active_jobs(), 0);  // Alice's job is not Bob's
  EXPECT_EQ(bob.quota().stored_bytes(), 0);
  EXPECT_EQ(bob.quota().max_active_jobs(), 5);

  ClientResult shown = RunClient(
      {"--server", server.address(), "--token", "alice-token", "info"});
  EXPECT_EQ(shown.exit_code, 0) << shown.err;
  EXPECT_NE(shown.out.find("quota of tenant alice:"), std::string::npos)
      << shown.out;
  EXPECT_NE(shown.out.find("active jobs: 1 of 5"), std::string::npos)
      << shown.out;

  auto ctx = Context("alice-token");
  pb::CancelJobRequest cancel;
  cancel.set_id(running.id());
  pb::Job cancelled;
  ASSERT_TRUE(stub->CancelJob(ctx.get(), cancel, &cancelled).ok());
  ASSERT_TRUE(WaitForState(stub.get(), running.id(), pb::CANCELLED, 60, nullptr,
                           "alice-token"));
  EXPECT_EQ(InfoFor(stub.get(), "alice-token").quota().active_jobs(), 0);
  RemoveTree(root);
}

}  // namespace
}  // namespace mg::testing
