// Admission before decode (issue 25): a photo's decode is priced from its
// header (width x height x depth) and refused before any pixel is decoded,
// registered captures and raw photos alike; submissions decode at most one
// job's memory of photos at once (server/upload/decode_gate.h).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "server/jobs/admission.h"
#include "server/upload/decode_gate.h"
#include "server/util/error_reason.h"
#include "tests/service/harness.h"
#include "tests/service/reason_matcher.h"

namespace mg::testing {
namespace {

using server::CaptureShape;
using server::DecodeGate;
using server::ImageDims;

constexpr int64_t kMiB = 1 << 20;

TEST(DecodeCost, PricesDepthSizeAndRegistrationsGreyCopies) {
  const ImageDims deep{7071, 7071, 2}, shallow{7071, 7071, 1};
  const int64_t pixels = int64_t{7071} * 7071;
  // Twice the decoded 3-channel image, once its float copy.
  EXPECT_EQ(server::PhotoDecodeBytes(shallow), pixels * (2 * 3 + 12));
  EXPECT_EQ(server::PhotoDecodeBytes(deep), pixels * (2 * 6 + 12));
  // Photos decode one at a time; registration keeps every grey copy.
  EXPECT_EQ(server::DecodeBytes({shallow, deep}, false),
            server::PhotoDecodeBytes(deep));
  EXPECT_EQ(server::DecodeBytes({shallow, deep}, true),
            server::PhotoDecodeBytes(deep) + 2 * pixels);

  server::AdmissionLimits limits;
  limits.max_job_memory = int64_t{1} << 30;
  CaptureShape shape{3, 256, server::PhotoDecodeBytes(deep), "02.png"};
  const Status s = server::Admit(PerPixel(5, 256), shape, nullptr, limits);
  EXPECT_EQ(s.code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(server::DetailOf(s).reason, server::Reason::kJobMemory);
  EXPECT_NE(s.message().find("decoding photo 02.png"), std::string::npos)
      << s.message();
  EXPECT_NE(s.message().find("--max-job-memory"), std::string::npos);
  shape.decode_bytes = 64 * kMiB;
  EXPECT_TRUE(server::Admit(PerPixel(5, 256), shape, nullptr, limits).ok());
}

TEST(DecodeCost, HeadersTellTheSampleDepth) {
  const std::string dir = MakeTempDir("mg-depth-");
  cv::Mat deep(3, 5, CV_16UC3, cv::Scalar(1, 2, 3));
  cv::Mat shallow(3, 5, CV_8UC3, cv::Scalar(1, 2, 3));
  ASSERT_TRUE(cv::imwrite(dir + "/deep.png", deep));
  ASSERT_TRUE(cv::imwrite(dir + "/shallow.png", shallow));
  ASSERT_TRUE(cv::imwrite(dir + "/shallow.jpg", shallow));
  for (const auto& [name, depth] : {std::pair<const char*, int>{"deep.png", 2},
                                    {"shallow.png", 1},
                                    {"shallow.jpg", 1}}) {
    auto dims = server::ReadImageDims(dir + "/" + name);
    ASSERT_TRUE(dims.ok()) << name << ": " << dims.status().message();
    EXPECT_EQ(dims->width, 5) << name;
    EXPECT_EQ(dims->height, 3) << name;
    EXPECT_EQ(dims->bytes_per_sample, depth) << name;
  }
  RemoveTree(dir);
}

TEST(DecodeGateShares, DecodesWaitForRoomAndGiveUpOrLeave) {
  DecodeGate gate(100, std::chrono::milliseconds(300));
  auto never = [] { return false; };
  auto first = gate.Acquire(60, never);
  ASSERT_TRUE(first.ok());
  // Another 60 does not fit beside it: after the wait, DECODES_BUSY.
  auto busy = gate.Acquire(60, never);
  EXPECT_EQ(busy.status().code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(server::DetailOf(busy.status()).reason,
            server::Reason::kDecodesBusy);
  // A client that went away stops waiting.
  auto gone = gate.Acquire(60, [] { return true; });
  EXPECT_EQ(gone.status().code(), StatusCode::kCancelled);
  // It starts once the first one's bytes are free.
  std::atomic<bool> started{false};
  std::thread second([&] {
    auto held = gate.Acquire(60, never);
    started = held.ok();
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(started);
  first->reset();
  second.join();
  EXPECT_TRUE(started);
  EXPECT_EQ(gate.in_use(), 0);
  // One decode alone always runs, even above the budget.
  auto alone = gate.Acquire(500, never);
  EXPECT_TRUE(alone.ok());
  EXPECT_EQ(gate.in_use(), 500);
}

// The process's peak resident set (VmHWM), in bytes.
int64_t PeakResidentBytes(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  int64_t kib = 0;
  while (status >> key) {
    if (key == "VmHWM:" && status >> kib) return kib * 1024;
  }
  return -1;
}

class DecodeBomb : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = MakeTempDir("mg-bomb-");
    WriteSyntheticCapture(root_ + "/capture", 3, 32);
    // 6000^2 16-bit RGB of one colour: about a megabyte on the wire, 216 MB
    // decoded and 864 MB at its decode peak.
    cv::Mat solid(6000, 6000, CV_16UC3, cv::Scalar(1000, 2000, 3000));
    const std::string first = root_ + "/capture/00.png";
    ASSERT_TRUE(cv::imwrite(first, solid, {cv::IMWRITE_PNG_COMPRESSION, 1}));
    std::printf("each bomb photo: %ju bytes on the wire\n",
                static_cast<uintmax_t>(std::filesystem::file_size(first)));
    for (const char* name : {"/01.png", "/02.png"}) {
      std::filesystem::copy_file(
          first, root_ + "/capture" + name,
          std::filesystem::copy_options::overwrite_existing);
    }
  }
  void TearDown() override { RemoveTree(root_); }

  // Submits the photos (raw or registered) to a server with 512 MiB a job,
  // expects the header-priced refusal and that nothing was decoded.
  void ExpectRefusedUndecoded(bool raw) {
    ServerProcess server(root_ + "/data",
                         {"--max-job-memory", std::to_string(512 * kMiB)});
    ASSERT_TRUE(server.Start()) << server.log_path();
    const int64_t before = PeakResidentBytes(server.pid());
    ASSERT_GT(before, 0);
    pb::SubmitHeader header;
    *header.mutable_options() = PerPixel(5, 32);
    if (raw) {
      header.mutable_raw_photos()->set_frame_size_cm(10);
      header.mutable_raw_photos()->set_frame_depth_cm(2);
    }
    std::map<std::string, std::string> files = ReadFolder(root_ + "/capture");
    if (raw) {  // registration takes photos alone
      for (auto it = files.begin(); it != files.end();) {
        it = it->first.size() > 4 &&
                     it->first.compare(it->first.size() - 4, 4, ".png") == 0
                 ? std::next(it)
                 : files.erase(it);
      }
    }
    auto stub = server.Stub();
    pb::Job job;
    const grpc::Status s = SubmitFiles(stub.get(), header, files, &job);
    EXPECT_THAT(s,
                IsRefusal(grpc::StatusCode::RESOURCE_EXHAUSTED, "JOB_MEMORY"));
    EXPECT_NE(s.error_message().find("decoding photo 00.png"),
              std::string::npos)
        << s.error_message();
    // A decode would have raised the peak by the 216 MB image at least.
    const int64_t grown = PeakResidentBytes(server.pid()) - before;
    EXPECT_LT(grown, 100 * kMiB) << grown / kMiB << " MiB";
    auto ctx = Context();
    pb::ServerInfo info;
    EXPECT_TRUE(stub->GetServerInfo(ctx.get(), {}, &info).ok());
  }

  std::string root_;
};

TEST_F(DecodeBomb, ARegisteredCaptureIsRefusedFromItsHeaders) {
  ExpectRefusedUndecoded(/*raw=*/false);
}

TEST_F(DecodeBomb, RawPhotosAreRefusedFromTheirHeaders) {
  // Registration used to price raw photos at 2048 px whatever their size.
  ExpectRefusedUndecoded(/*raw=*/true);
}

}  // namespace
}  // namespace mg::testing
