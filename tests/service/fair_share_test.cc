// Shared fairly (issue 25, item 3): one tenant holding all it may of
// staging leaves room for another; an upload holds a slot from its start
// and must send bytes, not empty messages, to stay alive; WatchJob streams
// are capped per job and per tenant.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "server/api/watcher_gate.h"
#include "server/util/error_reason.h"
#include "tests/service/harness.h"
#include "tests/service/reason_matcher.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;
using Files = std::map<std::string, std::string>;

constexpr char kHog[] = "hog-token";
constexpr char kOther[] = "other-token";

TEST(WatcherGate, CapsPerJobAndPerTenant) {
  server::WatcherGate gate({/*tenant_max_watchers=*/3,
                            /*job_max_watchers=*/2});
  auto a = gate.Enter("t", "j1"), b = gate.Enter("t", "j1");
  ASSERT_TRUE(a.ok() && b.ok());
  auto c = gate.Enter("t", "j1");
  EXPECT_THAT(c.status(), HasReason("WATCHERS_BUSY"));
  auto d = gate.Enter("t", "j2");
  ASSERT_TRUE(d.ok());
  auto e = gate.Enter("t", "j3");
  EXPECT_THAT(e.status(), HasReason("TENANT_WATCHERS_BUSY"));
  EXPECT_TRUE(gate.Enter("u", "j3").ok());  // another tenant
  a->reset();
  EXPECT_TRUE(gate.Enter("t", "j1").ok());
}

// A SubmitJob stream: the header (the files declared with `sizes`, which
// may be larger than `files`), then whatever the test sends.
class RawUpload {
 public:
  RawUpload(pb::MaterialGan::Stub* stub, const Files& files,
            const std::map<std::string, int64_t>& sizes,
            const std::string& token) {
    ctx_.AddMetadata("authorization", std::string("Bearer ") + token);
    writer_ = stub->SubmitJob(&ctx_, &job_);
    pb::SubmitJobRequest req;
    *req.mutable_header()->mutable_options() = PerPixel(2, 32);
    for (const auto& [name, bytes] : files) {
      pb::FileInfo* f = req.mutable_header()->add_files();
      f->set_name(name);
      f->set_size(sizes.count(name) ? sizes.at(name)
                                    : static_cast<int64_t>(bytes.size()));
    }
    writer_->Write(req);
  }
  // An empty chunk: a message without bytes.
  bool SendEmpty() {
    pb::SubmitJobRequest req;
    req.mutable_chunk()->set_name("00.png");
    return writer_->Write(req);
  }
  grpc::Status Cancel() {
    ctx_.TryCancel();
    return writer_->Finish();
  }
  // The server's answer to a stream it has ended.
  grpc::Status Finish() { return writer_->Finish(); }

 private:
  grpc::ClientContext ctx_;
  pb::Job job_;
  std::unique_ptr<grpc::ClientWriter<pb::SubmitJobRequest>> writer_;
};

class FairShare : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = MakeTempDir("mg-fair-");
    WriteSyntheticCapture(root_ + "/capture", 3, 32);
    std::ofstream(root_ + "/tokens")
        << std::string(kHog) + " hog\n" + kOther + " other\n";
  }
  static void TearDownTestSuite() { RemoveTree(root_); }
  static Files Good() { return ReadFolder(root_ + "/capture"); }
  static grpc::Status SubmitGood(ServerProcess* server,
                                 const std::string& token) {
    pb::SubmitHeader h;
    *h.mutable_options() = PerPixel(2, 32);
    pb::Job job;
    return SubmitFiles(server->Stub().get(), h, Good(), &job, token);
  }
  static inline std::string root_;
};

// The hog declares the largest upload over and over and trickles empty
// chunks: at the defaults (4 GiB of staging, 1 GiB a tenant, 512 MiB an
// upload) it holds two and is refused the rest; the other tenant submits.
TEST_F(FairShare, StagingHogLeavesRoomForAnotherTenant) {
  ServerProcess server(root_ + "/hog-data", {"--tokens", root_ + "/tokens"});
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  const Files files = Good();
  int64_t rest = 0;
  for (const auto& [name, bytes] : files) {
    if (name != "00.png") rest += static_cast<int64_t>(bytes.size());
  }
  const std::map<std::string, int64_t> largest = {
      {"00.png", (int64_t{512} << 20) - rest}};
  constexpr int kHogStreams = 8;  // 8 x 512 MiB: all of the 4 GiB
  std::vector<std::unique_ptr<RawUpload>> hog;
  for (int i = 0; i < kHogStreams; ++i) {
    hog.push_back(
        std::make_unique<RawUpload>(stub.get(), files, largest, kHog));
  }
  for (int round = 0; round < 3; ++round) {
    for (auto& u : hog) u->SendEmpty();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  }
  const grpc::Status other = SubmitGood(&server, kOther);
  EXPECT_TRUE(other.ok()) << other.error_code() << " " << other.error_message();
  int held = 0, refused = 0;
  for (auto& u : hog) {
    // A held stream still takes messages; a refused one has ended.
    if (u->SendEmpty()) {
      ++held;
      u->Cancel();
    } else {
      EXPECT_THAT(u->Finish(), IsRefusal(grpc::StatusCode::RESOURCE_EXHAUSTED,
                                         "TENANT_STAGING_FULL"));
      ++refused;
    }
  }
  EXPECT_EQ(held, 2);
  EXPECT_EQ(refused, kHogStreams - 2);
}

TEST_F(FairShare, EmptyChunksDoNotKeepAnUploadAlive) {
  ServerProcess server(root_ + "/idle-data", {"--tokens", root_ + "/tokens",
                                              "--upload-idle-timeout", "2"});
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  RawUpload upload(stub.get(), Good(), {}, kHog);
  const auto start = std::chrono::steady_clock::now();
  bool dropped = false;
  while (std::chrono::steady_clock::now() - start < std::chrono::seconds(12)) {
    if (!upload.SendEmpty()) {
      dropped = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  EXPECT_TRUE(dropped) << "empty chunks kept the upload alive for " << seconds
                       << " s";
  EXPECT_GT(seconds, 1.5);  // not before the timeout
  upload.Cancel();
}

// Streams that never send a header hold their slots.
TEST_F(FairShare, AnUploadCountsFromItsStart) {
  ServerProcess server(root_ + "/start-data",
                       {"--tokens", root_ + "/tokens", "--max-uploads", "2"});
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
  std::vector<std::unique_ptr<grpc::ClientWriter<pb::SubmitJobRequest>>> silent;
  pb::Job ignored;
  for (int i = 0; i < 2; ++i) {
    contexts.push_back(Context(kHog));
    silent.push_back(stub->SubmitJob(contexts.back().get(), &ignored));
  }
  // Once both silent streams have reached the server (on a loaded machine
  // that may take a while), they hold the slots: another upload is refused.
  const auto give_up = [] {
    return std::chrono::steady_clock::now() + std::chrono::seconds(20);
  };
  grpc::Status refused;
  for (auto until = give_up(); std::chrono::steady_clock::now() < until;) {
    refused = SubmitGood(&server, kOther);
    if (!refused.ok()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_THAT(refused,
              IsRefusal(grpc::StatusCode::RESOURCE_EXHAUSTED, "UPLOADS_BUSY"));
  for (size_t i = 0; i < silent.size(); ++i) {
    contexts[i]->TryCancel();
    silent[i]->Finish();
  }
  // The slots are free again, once the server has seen the cancellations.
  grpc::Status after;
  for (auto until = give_up(); std::chrono::steady_clock::now() < until;) {
    after = SubmitGood(&server, kOther);
    if (after.ok()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(after.ok()) << after.error_message();
}

TEST_F(FairShare, WatchersAreCappedPerJobAndPerTenant) {
  constexpr int kPerJob = 3, kPerTenant = 4;
  ServerProcess server(root_ + "/watch-data",
                       {"--tokens", root_ + "/tokens", "--job-max-watchers",
                        std::to_string(kPerJob), "--tenant-max-watchers",
                        std::to_string(kPerTenant)});
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  // Two jobs that outlast the test: the first runs, the second waits.
  std::vector<std::string> ids;
  for (int i = 0; i < 2; ++i) {
    pb::SubmitHeader h;
    *h.mutable_options() = PerPixel(1000000, 32);
    pb::Job job;
    ASSERT_TRUE(SubmitFiles(stub.get(), h, Good(), &job, kHog).ok());
    ids.push_back(job.id());
  }
  struct Watcher {
    std::unique_ptr<grpc::ClientContext> ctx;
    std::unique_ptr<grpc::ClientReader<pb::JobEvent>> reader;
  };
  std::vector<Watcher> open;
  // Opens a watcher; true once its first event arrived (it holds a place).
  auto watch = [&](const std::string& id, const std::string& token,
                   grpc::Status* refusal) {
    Watcher w{Context(token), nullptr};
    pb::WatchJobRequest r;
    r.set_id(id);
    w.reader = stub->WatchJob(w.ctx.get(), r);
    pb::JobEvent e;
    if (w.reader->Read(&e)) {
      open.push_back(std::move(w));
      return true;
    }
    *refusal = w.reader->Finish();
    return false;
  };
  grpc::Status refusal;
  for (int i = 0; i < kPerJob; ++i) ASSERT_TRUE(watch(ids[0], kHog, &refusal));
  EXPECT_FALSE(watch(ids[0], kHog, &refusal));
  EXPECT_THAT(refusal,
              IsRefusal(grpc::StatusCode::RESOURCE_EXHAUSTED, "WATCHERS_BUSY"));
  ASSERT_TRUE(watch(ids[1], kHog, &refusal));
  EXPECT_FALSE(watch(ids[1], kHog, &refusal));
  EXPECT_THAT(refusal, IsRefusal(grpc::StatusCode::RESOURCE_EXHAUSTED,
                                 "TENANT_WATCHERS_BUSY"));
  // A place frees when its watcher goes.
  open.front().ctx->TryCancel();
  open.front().reader->Finish();
  open.erase(open.begin());
  bool again = false;
  for (int i = 0; i < 50 && !again; ++i) {
    again = watch(ids[1], kHog, &refusal);
    if (!again) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(again) << refusal.error_message();
  for (Watcher& w : open) {
    w.ctx->TryCancel();
    w.reader->Finish();
  }
}

}  // namespace
}  // namespace mg::testing
