// Hostile submissions against a live mgserver (issue 12): crafted names,
// sizes, options, bombs, text fields and calibration values, other
// tenants' jobs, a raced idempotency key, vanished and idle uploads, and a
// second server on the same data. Each is refused with a status that says
// what to fix (never INTERNAL or UNKNOWN) and the server keeps answering.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <thread>

#include "grpc/health/v1/health.grpc.pb.h"
#include "tests/service/harness.h"
#include "tests/service/reason_matcher.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;
using Files = std::map<std::string, std::string>;

constexpr char kAlice[] = "alice-token";
constexpr char kBob[] = "bob-token";
// Room for the six racers of one key; the seventh upload of a tenant waits.
constexpr int kTenantUploads = 6;

// A PNG signature and IHDR claiming `w` x `h`, then nothing decodable.
std::string PngHeader(uint32_t w, uint32_t h) {
  std::string s("\x89PNG\r\n\x1a\n", 8);
  s += std::string("\0\0\0\x0dIHDR", 8);
  for (uint32_t v : {w, h}) {
    for (int k = 3; k >= 0; --k) s += static_cast<char>((v >> (8 * k)) & 0xFF);
  }
  s += std::string("\x08\x02\0\0\0", 5);
  return s + std::string(64, '\0');
}

bool Serving(const ServerProcess& server) {
  auto channel =
      grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());
  auto health = grpc::health::v1::Health::NewStub(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
  grpc::health::v1::HealthCheckResponse resp;
  return health->Check(&ctx, {}, &resp).ok() &&
         resp.status() == grpc::health::v1::HealthCheckResponse::SERVING;
}

// Whether `dir` holds no file (or is absent). Empty folders do not count: a
// server on a shared store stages under a folder of its replica's name.
bool FolderEmpty(const std::string& dir) {
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (!it->is_directory(ec)) return false;
  }
  return true;
}

// What is left in `dir`, for a failure message.
std::string Listing(const std::string& dir) {
  std::string names;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    names += it->path().string() + "\n";
  }
  return names;
}

// Polls until `dir` holds no file.
bool WaitEmpty(const std::string& dir, double seconds) {
  auto deadline = std::chrono::steady_clock::now() +
                  std::chrono::milliseconds(static_cast<int>(seconds * 1000));
  while (std::chrono::steady_clock::now() < deadline) {
    if (FolderEmpty(dir)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return FolderEmpty(dir);
}

// An upload held open: the header and a first piece of every file sent.
class OpenUpload {
 public:
  OpenUpload(pb::MaterialGan::Stub* stub, const pb::SubmitHeader& header,
             const Files& files, const std::string& token)
      : files_(files) {
    if (!token.empty()) ctx_.AddMetadata("authorization", "Bearer " + token);
    writer_ = stub->SubmitJob(&ctx_, &job_);
    pb::SubmitJobRequest req;
    *req.mutable_header() = header;
    for (const auto& [name, bytes] : files_) {
      pb::FileInfo* f = req.mutable_header()->add_files();
      f->set_name(name);
      f->set_size(static_cast<int64_t>(bytes.size()));
    }
    writer_->Write(req);
    for (const auto& [name, bytes] : files_) Send(name, 0, bytes.size() / 2);
  }
  // Sends the rest and returns the server's answer.
  grpc::Status Finish() {
    for (const auto& [name, bytes] : files_) {
      Send(name, bytes.size() / 2, bytes.size());
    }
    writer_->WritesDone();
    return writer_->Finish();
  }
  grpc::Status Vanish() {
    ctx_.TryCancel();
    return writer_->Finish();
  }
  // Waits for the server to end the call (e.g. for idleness).
  grpc::Status AwaitEnd() { return writer_->Finish(); }
  const pb::Job& job() const { return job_; }

 private:
  void Send(const std::string& name, size_t from, size_t to) {
    constexpr size_t kChunk = 1 << 20;
    for (size_t at = from; at < to; at += kChunk) {
      pb::SubmitJobRequest req;
      pb::FileChunk* c = req.mutable_chunk();
      c->set_name(name);
      c->set_offset(static_cast<int64_t>(at));
      c->set_data(files_.at(name).substr(at, std::min(kChunk, to - at)));
      if (!writer_->Write(req)) return;
    }
  }

  Files files_;
  grpc::ClientContext ctx_;
  pb::Job job_;
  std::unique_ptr<grpc::ClientWriter<pb::SubmitJobRequest>> writer_;
};

class HostileSubmit : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = MakeTempDir("mg-hostile-");
    WriteSyntheticCapture(root_ + "/capture", 3, 32);
    std::ofstream(root_ + "/tokens")
        << std::string(kAlice) + " alice\n" + kBob + " bob\n";
    server_ = new ServerProcess(
        root_ + "/data",
        {"--tokens", root_ + "/tokens", "--tenant-max-uploads",
         std::to_string(kTenantUploads), "--upload-idle-timeout", "5"});
    ASSERT_TRUE(server_->Start()) << server_->log_path();
  }
  static void TearDownTestSuite() {
    delete server_;
    RemoveTree(root_);
  }
  static Files Good() { return ReadFolder(root_ + "/capture"); }
  static grpc::Status Submit(const Files& files, pb::SubmitHeader header = {},
                             pb::Job* job = nullptr,
                             const std::string& token = kAlice) {
    if (!header.has_options()) *header.mutable_options() = PerPixel(2, 32);
    auto stub = server_->Stub();
    pb::Job ignored;
    return SubmitFiles(stub.get(), header, files, job ? job : &ignored, token);
  }
  static inline std::string root_;
  static inline ServerProcess* server_ = nullptr;
};

TEST_F(HostileSubmit, CraftedRequestsAreRefusedWithTheirCode) {
  struct Case {
    const char* name;
    std::function<grpc::Status()> submit;
    grpc::StatusCode code;
    const char* message;  // must appear in the error message
    const char* reason;   // ErrorInfo.reason
  };
  auto with = [](std::function<void(Files&)> edit) {
    Files f = Good();
    edit(f);
    return Submit(f);
  };
  auto header = [](std::function<void(pb::SubmitHeader&)> edit) {
    pb::SubmitHeader h;
    *h.mutable_options() = PerPixel(2, 32);
    edit(h);
    return Submit(Good(), h);
  };
  const std::vector<Case> cases = {
      {"view number overflows int",
       [&] {
         return with([](Files& f) {
           f["99999999999.png"] = f["02.png"];
           f.erase("02.png");
         });
       },
       grpc::StatusCode::INVALID_ARGUMENT, "99999999999.png",
       "INVALID_CAPTURE"},
      {"photo not named by view",
       [&] {
         return with([](Files& f) {
           f["cover.png"] = f["02.png"];
           f.erase("02.png");
         });
       },
       grpc::StatusCode::INVALID_ARGUMENT, "cover.png", "INVALID_CAPTURE"},
      {"path in a name",
       [&] {
         return with([](Files& f) {
           f["../00.png"] = f["00.png"];
           f.erase("00.png");
         });
       },
       grpc::StatusCode::INVALID_ARGUMENT, "plain name", "INVALID_ARGUMENT"},
      {"control character in a name",
       [&] {
         return with([](Files& f) {
           f["0\n1.png"] = f["01.png"];
           f.erase("01.png");
         });
       },
       grpc::StatusCode::INVALID_ARGUMENT, "files[].name", "INVALID_ARGUMENT"},
      {"PNG bomb header 100000x100000",
       [&] {
         return with([](Files& f) { f["01.png"] = PngHeader(100000, 100000); });
       },
       grpc::StatusCode::RESOURCE_EXHAUSTED, "--max-pixels", "PIXELS_TOO_MANY"},
      {"PNG header claiming 2^32-1 square",
       [&] {
         return with([](Files& f) {
           f["01.png"] = PngHeader(0xFFFFFFFFu, 0xFFFFFFFFu);
         });
       },
       grpc::StatusCode::RESOURCE_EXHAUSTED, "--max-pixels", "PIXELS_TOO_MANY"},
      {"declared sizes that overflow",
       [&] {
         pb::SubmitHeader h;
         *h.mutable_options() = PerPixel(2, 32);
         for (const auto& [name, bytes] : Good()) {
           pb::FileInfo* f = h.add_files();
           f->set_name(name);
           f->set_size(INT64_MAX / 2);
         }
         return Submit(Good(), h);
       },
       // The first file over its own cap answers before the sum overflows.
       grpc::StatusCode::INVALID_ARGUMENT, "is too large", "FILE_TOO_LARGE"},
      {"4 MB label",
       [&] {
         return header([](pb::SubmitHeader& h) {
           h.set_label(std::string(4 << 20, 'x'));
         });
       },
       grpc::StatusCode::INVALID_ARGUMENT, "label", "INVALID_ARGUMENT"},
      {"label not UTF-8",
       [&] {
         return header([](pb::SubmitHeader& h) { h.set_label("\xFF\xFE"); });
       },
       // proto3 refuses a string that is not UTF-8 while parsing: the
       // header never reaches the label check, and is refused as absent.
       grpc::StatusCode::INVALID_ARGUMENT, "must be the header",
       "INVALID_ARGUMENT"},
      {"long idempotency key",
       [&] {
         return header([](pb::SubmitHeader& h) {
           h.set_idempotency_key(std::string(1000, 'k'));
         });
       },
       grpc::StatusCode::INVALID_ARGUMENT, "idempotency_key",
       "INVALID_ARGUMENT"},
      {"holdout of every photo",
       [&] {
         return header(
             [](pb::SubmitHeader& h) { h.mutable_options()->set_holdout(3); });
       },
       grpc::StatusCode::INVALID_ARGUMENT, "options.holdout",
       "INVALID_ARGUMENT"},
      {"negative iterations",
       [&] {
         return header([](pb::SubmitHeader& h) {
           h.mutable_options()->set_iterations(-1);
         });
       },
       grpc::StatusCode::INVALID_ARGUMENT, "options.iterations",
       "INVALID_ARGUMENT"},
      {"infinite time budget",
       [&] {
         return header([](pb::SubmitHeader& h) {
           h.mutable_options()->set_time_budget_s(1.0 / 0.0);
         });
       },
       grpc::StatusCode::INVALID_ARGUMENT, "options.time_budget_s",
       "INVALID_ARGUMENT"},
      {"unknown enum value",
       [&] {
         return header([](pb::SubmitHeader& h) {
           h.mutable_options()->set_method(static_cast<pb::Method>(77));
         });
       },
       grpc::StatusCode::INVALID_ARGUMENT, "options.method",
       "INVALID_ARGUMENT"},
      {"raw photos with the material below the frame",
       [&] {
         pb::SubmitHeader h;
         *h.mutable_options() = PerPixel(2, 32);
         h.mutable_raw_photos()->set_frame_size_cm(10);
         h.mutable_raw_photos()->set_frame_depth_cm(12);
         Files f = Good();
         return Submit({{"a.png", f["00.png"]}, {"b.png", f["01.png"]}}, h);
       },
       grpc::StatusCode::INVALID_ARGUMENT, "raw_photos", "INVALID_ARGUMENT"},
      {"negative light power",
       [&] {
         return with([](Files& f) { f["light_power.txt"] = "-5,1,1\n"; });
       },
       grpc::StatusCode::INVALID_ARGUMENT, "light_power.txt",
       "INVALID_CAPTURE"},
      {"light_power.txt missing",
       [&] { return with([](Files& f) { f.erase("light_power.txt"); }); },
       grpc::StatusCode::INVALID_ARGUMENT, "light_power.txt",
       "INVALID_CAPTURE"},
      {"light power of two rows",
       [&] {
         return with([](Files& f) { f["light_power.txt"] = "1,1,1\n2,2,2\n"; });
       },
       grpc::StatusCode::INVALID_ARGUMENT, "light_power.txt",
       "INVALID_CAPTURE"},
      {"camera below the surface",
       [&] {
         return with([](Files& f) {
           f["camera_pos.txt"] = "0,0,17\n1,0,-3\n0,1,17\n";
         });
       },
       grpc::StatusCode::INVALID_ARGUMENT, "camera_pos.txt line 2",
       "INVALID_CAPTURE"},
      {"size NaN",
       [&] { return with([](Files& f) { f["image_size.txt"] = "nan\n"; }); },
       grpc::StatusCode::INVALID_ARGUMENT, "image_size.txt", "INVALID_CAPTURE"},
      {"more calibration rows than photos",
       [&] {
         return with([](Files& f) {
           f["light_pos.txt"] += "0,0,17\n";
           f["camera_pos.txt"] += "0,0,17\n";
         });
       },
       grpc::StatusCode::INVALID_ARGUMENT, "camera_pos.txt", "INVALID_CAPTURE"},
      {"non-square photo",
       [&] {
         return with([](Files& f) {
           std::vector<uchar> png;
           cv::imencode(".png", cv::Mat(32, 40, CV_8UC3, cv::Scalar(9)), png);
           for (const char* n : {"00.png", "01.png", "02.png"}) {
             f[n] = std::string(png.begin(), png.end());
           }
         });
       },
       grpc::StatusCode::INVALID_ARGUMENT, "square", "INVALID_CAPTURE"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    grpc::Status s = c.submit();
    EXPECT_EQ(s.error_code(), c.code) << s.error_message();
    EXPECT_NE(s.error_message().find(c.message), std::string::npos)
        << s.error_message().substr(0, 300);
    EXPECT_THAT(s, HasReason(c.reason)) << s.error_message().substr(0, 300);
    EXPECT_TRUE(Serving(*server_));
  }
  EXPECT_TRUE(WaitEmpty(server_->data_dir() + "/staging", 5))
      << Listing(server_->data_dir() + "/staging");
}

TEST_F(HostileSubmit, OtherTenantsJobsDoNotExist) {
  pb::Job job;
  ASSERT_TRUE(Submit(Good(), {}, &job).ok());
  auto stub = server_->Stub();
  auto expect_not_found = [&](const char* rpc, const grpc::Status& s) {
    SCOPED_TRACE(rpc);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND) << s.error_message();
    EXPECT_THAT(s, HasReason("NOT_FOUND"));
    // Word for word what a job that never existed gets.
    EXPECT_EQ(s.error_message(), "job " + job.id() + " not found");
  };
  pb::Job seen;
  {
    auto ctx = Context(kBob);
    pb::GetJobRequest r;
    r.set_id(job.id());
    expect_not_found("GetJob", stub->GetJob(ctx.get(), r, &seen));
  }
  {
    auto ctx = Context(kBob);
    pb::WatchJobRequest r;
    r.set_id(job.id());
    auto reader = stub->WatchJob(ctx.get(), r);
    pb::JobEvent e;
    EXPECT_FALSE(reader->Read(&e));
    expect_not_found("WatchJob", reader->Finish());
  }
  {
    auto ctx = Context(kBob);
    pb::CancelJobRequest r;
    r.set_id(job.id());
    expect_not_found("CancelJob", stub->CancelJob(ctx.get(), r, &seen));
  }
  {
    auto ctx = Context(kBob);
    pb::DownloadResultsRequest r;
    r.set_id(job.id());
    auto reader = stub->DownloadResults(ctx.get(), r);
    pb::FileChunk c;
    EXPECT_FALSE(reader->Read(&c));
    expect_not_found("DownloadResults", reader->Finish());
  }
  {
    auto ctx = Context(kBob);
    pb::DeleteJobRequest r;
    r.set_id(job.id());
    pb::DeleteJobResponse resp;
    expect_not_found("DeleteJob", stub->DeleteJob(ctx.get(), r, &resp));
  }
  {
    auto ctx = Context(kBob);
    pb::GetJobRequest r;
    r.set_id("0123456789abcdef");  // no such job anywhere
    grpc::Status s = stub->GetJob(ctx.get(), r, &seen);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND);
    EXPECT_THAT(s, HasReason("NOT_FOUND"));
  }
  // Alice's job is untouched by all of that.
  EXPECT_TRUE(
      WaitForState(stub.get(), job.id(), pb::SUCCEEDED, 60, nullptr, kAlice));
}

TEST_F(HostileSubmit, RacedIdempotencyKeyMakesOneJob) {
  pb::SubmitHeader h;
  *h.mutable_options() = PerPixel(2, 32);
  h.set_idempotency_key("race-1");
  h.set_label("raced");
  constexpr int kRacers = 6;
  std::vector<grpc::Status> status(kRacers);
  std::vector<pb::Job> jobs(kRacers);
  std::vector<std::thread> threads;
  std::atomic<bool> go{false};
  for (int i = 0; i < kRacers; ++i) {
    threads.emplace_back([&, i] {
      while (!go) std::this_thread::yield();
      status[i] = Submit(Good(), h, &jobs[i], kBob);
    });
  }
  go = true;
  for (auto& t : threads) t.join();
  std::set<std::string> ids;
  for (int i = 0; i < kRacers; ++i) {
    EXPECT_TRUE(status[i].ok()) << status[i].error_message();
    ids.insert(jobs[i].id());
  }
  EXPECT_EQ(ids.size(), 1u);
  auto stub = server_->Stub();
  auto ctx = Context(kBob);
  pb::ListJobsRequest list_req;
  list_req.set_label_filter("raced");
  pb::ListJobsResponse list;
  ASSERT_TRUE(stub->ListJobs(ctx.get(), list_req, &list).ok());
  int raced = 0;
  for (const pb::Job& j : list.jobs()) raced += j.label() == "raced";
  EXPECT_EQ(raced, 1);

  // The key with another label, or other bytes: ALREADY_EXISTS.
  pb::SubmitHeader other = h;
  other.set_label("something else");
  grpc::Status s = Submit(Good(), other, nullptr, kBob);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::ALREADY_EXISTS)
      << s.error_message();
  EXPECT_THAT(s, HasReason("ALREADY_EXISTS"));
  EXPECT_EQ(client::ErrorDetailsOf(s).metadata["job_id"], *ids.begin());
  EXPECT_NE(s.error_message().find(*ids.begin()), std::string::npos);
  Files changed = Good();
  changed["image_size.txt"] = "6.9\n";
  s = Submit(changed, h, nullptr, kBob);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::ALREADY_EXISTS);
  EXPECT_THAT(s, HasReason("ALREADY_EXISTS"));
  // Another tenant may use the same key for its own job.
  pb::Job alices;
  ASSERT_TRUE(Submit(Good(), h, &alices).ok());
  EXPECT_NE(alices.id(), *ids.begin());
}

TEST_F(HostileSubmit, VanishedAndIdleUploadsLeaveNothing) {
  const std::string staging = server_->data_dir() + "/staging";
  auto stub = server_->Stub();
  pb::SubmitHeader h;
  *h.mutable_options() = PerPixel(2, 32);
  h.set_label("vanished");
  {
    OpenUpload upload(stub.get(), h, Good(), kAlice);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    grpc::Status s = upload.Vanish();
    EXPECT_EQ(s.error_code(), grpc::StatusCode::CANCELLED);
    EXPECT_THAT(s, HasReason(""));  // gRPC's own: the client cancelled
  }
  EXPECT_TRUE(WaitEmpty(staging, 5)) << Listing(staging);
  {
    // Sends half, then nothing: dropped after --upload-idle-timeout 5.
    OpenUpload upload(stub.get(), h, Good(), kAlice);
    const auto t0 = std::chrono::steady_clock::now();
    grpc::Status s = upload.AwaitEnd();
    const double waited =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
            .count();
    EXPECT_FALSE(s.ok());
    EXPECT_NE(s.error_code(), grpc::StatusCode::INTERNAL);
    EXPECT_NE(s.error_code(), grpc::StatusCode::UNKNOWN);
    // The server cancels the stalled call to stop waiting on its reads, so
    // the client gets gRPC's CANCELLED without details (the server's log
    // has the DEADLINE_EXCEEDED refusal, docs/api.md).
    EXPECT_EQ(s.error_code(), grpc::StatusCode::CANCELLED) << s.error_message();
    EXPECT_THAT(s, HasReason(""));
    EXPECT_LT(waited, 10);
  }
  EXPECT_TRUE(WaitEmpty(staging, 5)) << Listing(staging);
  // Nothing was committed, and the server answers.
  auto ctx = Context(kAlice);
  pb::ListJobsRequest req;
  req.set_label_filter("vanished");
  pb::ListJobsResponse list;
  ASSERT_TRUE(stub->ListJobs(ctx.get(), req, &list).ok());
  for (const pb::Job& j : list.jobs()) EXPECT_NE(j.label(), "vanished");
  EXPECT_TRUE(Serving(*server_));
}

TEST_F(HostileSubmit, TenantUploadCap) {
  auto stub = server_->Stub();
  pb::SubmitHeader h;
  *h.mutable_options() = PerPixel(2, 32);
  std::vector<std::unique_ptr<OpenUpload>> held;
  for (int i = 0; i < kTenantUploads; ++i) {
    held.push_back(std::make_unique<OpenUpload>(stub.get(), h, Good(), kAlice));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  grpc::Status over = Submit(Good(), h);
  EXPECT_EQ(over.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED)
      << over.error_message();
  EXPECT_NE(over.error_message().find("--tenant-max-uploads"),
            std::string::npos);
  EXPECT_THAT(over, HasReason("TENANT_UPLOADS_BUSY"));
  const client::ErrorDetails details = client::ErrorDetailsOf(over);
  EXPECT_EQ(details.metadata.at("limit"), "--tenant-max-uploads");
  EXPECT_EQ(details.metadata.at("limit_value"), std::to_string(kTenantUploads));
  ASSERT_TRUE(details.retry_delay_s.has_value());
  EXPECT_GT(*details.retry_delay_s, 0);
  // Another tenant is not held up by Alice's uploads.
  EXPECT_TRUE(Submit(Good(), h, nullptr, kBob).ok());
  for (auto& u : held) EXPECT_TRUE(u->Finish().ok());
}

// The defaults admit 8 concurrent uploads of 15 MB from one tenant.
TEST(UploadDefaults, EightConcurrentFifteenMegabyteUploads) {
  const std::string root = MakeTempDir("mg-upload8-");
  cv::Mat noise(2240, 2240, CV_8UC3);
  cv::randu(noise, 0, 256);
  std::vector<uchar> png;
  ASSERT_TRUE(cv::imencode(".png", noise, png));
  ASSERT_GE(png.size(), 15'000'000u);
  const Files files = {{"00.png", std::string(png.begin(), png.end())},
                       {"camera_pos.txt", "0,0,17\n"},
                       {"light_pos.txt", "0,0,17\n"},
                       {"image_size.txt", "6.8\n"},
                       {"light_power.txt", "1500,1500,1500\n"}};
  ServerProcess server(root + "/data");
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  std::vector<std::unique_ptr<OpenUpload>> uploads;
  for (int i = 0; i < 8; ++i) {
    pb::SubmitHeader h;
    *h.mutable_options() = PerPixel(1, 32);
    h.mutable_options()->set_seed(i);
    uploads.push_back(std::make_unique<OpenUpload>(stub.get(), h, files, ""));
  }
  std::set<std::string> ids;
  for (auto& u : uploads) {
    grpc::Status s = u->Finish();
    EXPECT_TRUE(s.ok()) << s.error_message();
    ids.insert(u->job().id());
  }
  EXPECT_EQ(ids.size(), 8u);
  for (const std::string& id : ids) {  // the runs are not what is tested
    auto ctx = Context();
    pb::DeleteJobRequest r;
    r.set_id(id);
    pb::DeleteJobResponse resp;
    EXPECT_TRUE(stub->DeleteJob(ctx.get(), r, &resp).ok());
  }
  std::error_code ec;  // a deleted running job's files go as it stops
  fs::remove_all(root, ec);
}

TEST(DataDirectory, SecondServerExitsAndChangesNothing) {
  const std::string root = MakeTempDir("mg-twoservers-");
  WriteSyntheticCapture(root + "/capture", 3, 32);
  ServerProcess first(root + "/data");
  ASSERT_TRUE(first.Start()) << first.log_path();
  auto stub = first.Stub();
  pb::SubmitHeader h;
  *h.mutable_options() = PerPixel(400, 32);
  pb::Job job;
  ASSERT_TRUE(
      SubmitFiles(stub.get(), h, ReadFolder(root + "/capture"), &job).ok());
  // An upload in flight on the first server while the second starts.
  pb::SubmitHeader h2;
  *h2.mutable_options() = PerPixel(2, 32);
  OpenUpload in_flight(stub.get(), h2, ReadFolder(root + "/capture"), "");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_FALSE(FolderEmpty(root + "/data/staging"));

  ServerProcess second(root + "/data");
  EXPECT_FALSE(second.Start());
  std::ifstream log(second.log_path());
  std::string text((std::istreambuf_iterator<char>(log)), {});
  EXPECT_NE(text.find("in use by another mgserver"), std::string::npos) << text;

  EXPECT_TRUE(in_flight.Finish().ok());
  pb::Job done;
  EXPECT_TRUE(WaitForState(stub.get(), job.id(), pb::SUCCEEDED, 120, &done));
  EXPECT_EQ(done.attempts(), 1);  // never requeued by the second server
  EXPECT_TRUE(
      WaitForState(stub.get(), in_flight.job().id(), pb::SUCCEEDED, 120));
  RemoveTree(root);
}

TEST(Tokens, ClearTextWarningOffLoopbackOnly) {
  const std::string root = MakeTempDir("mg-cleartext-");
  std::ofstream(root + "/tokens") << "t1 alice\n";
  // On every interface until the warning shows (start-up is slow on a loaded
  // machine), then SIGTERM through `timeout`, which passes it on.
  const std::string cmd =
      "timeout -s TERM 120 " + std::string(MG_BINARY_DIR) +
      "/server/mgserver --listen 0.0.0.0:" + std::to_string(FreePort()) +
      " --data " + root + "/data --metrics-listen off --tokens " + root +
      "/tokens > " + root + "/log 2>&1 & echo $! > " + root + "/pid";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string warning = "tokens without TLS";
  const auto give_up =
      std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (Slurp(root + "/log").find(warning) == std::string::npos &&
         std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::system(("kill $(cat " + root + "/pid); while kill -0 $(cat " + root +
               "/pid) 2>/dev/null; do sleep 0.1; done")
                  .c_str());
  EXPECT_NE(Slurp(root + "/log").find(warning), std::string::npos)
      << Slurp(root + "/log");
  ServerProcess loopback(root + "/data2", {"--tokens", root + "/tokens"});
  ASSERT_TRUE(loopback.Start()) << loopback.log_path();
  EXPECT_EQ(Slurp(loopback.log_path()).find(warning), std::string::npos);
  loopback.Terminate();
  RemoveTree(root);
}

}  // namespace
}  // namespace mg::testing
