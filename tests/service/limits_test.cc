// Admission limits through the real server: the queue bound over all
// tenants (--queue-limit) and the per-tenant bounds (--tenant-max-queued,
// --tenant-max-bytes) refuse with RESOURCE_EXHAUSTED and free up again.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/service/harness.h"
#include "tests/service/reason_matcher.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

constexpr int kEndless = 1'000'000;

class Limits : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = MakeTempDir("mg-limits-");
    WriteSyntheticCapture(root_ + "/capture", 3, 32);
    files_ = ReadFolder(root_ + "/capture");
    std::ofstream(root_ + "/tokens") << "alice-token alice\nbob-token bob\n";
  }
  void TearDown() override { RemoveTree(root_); }

  grpc::Status Submit(const ServerProcess& server, int iterations, int seed,
                      const std::string& token, pb::Job* job) {
    auto stub = server.Stub();
    pb::SubmitHeader header;
    *header.mutable_options() = PerPixel(iterations, 32);
    header.mutable_options()->set_seed(seed);  // no cache answers
    return SubmitFiles(stub.get(), header, files_, job, token);
  }
  void Cancel(const ServerProcess& server, const std::string& id,
              const std::string& token) {
    auto stub = server.Stub();
    auto ctx = Context(token);
    pb::CancelJobRequest req;
    req.set_id(id);
    pb::Job job;
    ASSERT_TRUE(stub->CancelJob(ctx.get(), req, &job).ok());
  }

  std::string root_;
  std::map<std::string, std::string> files_;
};

TEST_F(Limits, QueueLimitCountsWaitingJobsOfAllTenants) {
  ServerProcess server(root_ + "/data",
                       {"--workers", "1", "--queue-limit", "2", "--tokens",
                        root_ + "/tokens", "--tenant-max-queued", "0"});
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  pb::Job running, a, b, refused;
  ASSERT_TRUE(Submit(server, kEndless, 1, "alice-token", &running).ok());
  ASSERT_TRUE(WaitForState(stub.get(), running.id(), pb::RUNNING, 30, nullptr,
                           "alice-token"));
  ASSERT_TRUE(Submit(server, 3, 2, "alice-token", &a).ok());
  ASSERT_TRUE(Submit(server, 3, 3, "bob-token", &b).ok());
  grpc::Status full = Submit(server, 3, 4, "bob-token", &refused);
  EXPECT_EQ(full.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(full.error_message().find("queue is full"), std::string::npos)
      << full.error_message();
  EXPECT_THAT(full, HasReason("QUEUE_FULL"));
  const client::ErrorDetails details = client::ErrorDetailsOf(full);
  EXPECT_EQ(details.metadata.at("limit"), "--queue-limit");
  EXPECT_EQ(details.metadata.at("limit_value"), "2");
  EXPECT_EQ(details.metadata.at("value"), "2");
  ASSERT_TRUE(details.retry_delay_s.has_value());
  EXPECT_GT(*details.retry_delay_s, 0);
  // A place frees up when a waiting job leaves the queue.
  ASSERT_NO_FATAL_FAILURE(Cancel(server, a.id(), "alice-token"));
  EXPECT_TRUE(Submit(server, 3, 4, "bob-token", &refused).ok());
  ASSERT_NO_FATAL_FAILURE(Cancel(server, running.id(), "alice-token"));
}

TEST_F(Limits, TenantLimitsBindOneTenantOnly) {
  ServerProcess server(root_ + "/data",
                       {"--workers", "1", "--tokens", root_ + "/tokens",
                        "--tenant-max-queued", "2"});
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  pb::Job running, queued, refused, bobs;
  ASSERT_TRUE(Submit(server, kEndless, 1, "alice-token", &running).ok());
  ASSERT_TRUE(Submit(server, 3, 2, "alice-token", &queued).ok());
  // Running and queued both count against the tenant's two.
  grpc::Status over = Submit(server, 3, 3, "alice-token", &refused);
  EXPECT_EQ(over.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(over.error_message().find("tenant quota"), std::string::npos)
      << over.error_message();
  EXPECT_THAT(over, HasReason("TENANT_QUOTA"));
  EXPECT_EQ(client::ErrorDetailsOf(over).metadata["limit_value"], "2");
  EXPECT_TRUE(Submit(server, 3, 4, "bob-token", &bobs).ok());
  ASSERT_NO_FATAL_FAILURE(Cancel(server, running.id(), "alice-token"));
  EXPECT_TRUE(WaitForState(stub.get(), queued.id(), pb::SUCCEEDED, 60, nullptr,
                           "alice-token"));
  EXPECT_TRUE(Submit(server, 3, 5, "alice-token", &refused).ok());
}

TEST_F(Limits, TenantStorageQuotaCountsWhatIsKept) {
  int64_t capture_bytes = 0;
  for (const auto& [name, bytes] : files_) capture_bytes += bytes.size();
  // Room for one job's upload and results, not for a second upload.
  const int64_t quota = capture_bytes * 3 / 2;
  ServerProcess server(root_ + "/data",
                       {"--tokens", root_ + "/tokens", "--tenant-max-bytes",
                        std::to_string(quota)});
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  pb::Job first, second;
  ASSERT_TRUE(Submit(server, 3, 1, "alice-token", &first).ok());
  ASSERT_TRUE(WaitForState(stub.get(), first.id(), pb::SUCCEEDED, 60, nullptr,
                           "alice-token"));
  grpc::Status over = Submit(server, 3, 2, "alice-token", &second);
  EXPECT_EQ(over.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(over.error_message().find("storage quota"), std::string::npos)
      << over.error_message();
  EXPECT_THAT(over, HasReason("TENANT_STORAGE_QUOTA"));
  // Retrying does not free storage: no RetryInfo.
  EXPECT_FALSE(client::ErrorDetailsOf(over).retry_delay_s.has_value());
  EXPECT_TRUE(Submit(server, 3, 3, "bob-token", &second).ok());
  {
    auto ctx = Context("alice-token");
    pb::DeleteJobRequest req;
    req.set_id(first.id());
    pb::DeleteJobResponse reply;
    ASSERT_TRUE(stub->DeleteJob(ctx.get(), req, &reply).ok());
  }
  EXPECT_TRUE(Submit(server, 3, 2, "alice-token", &second).ok());
}

}  // namespace
}  // namespace mg::testing
