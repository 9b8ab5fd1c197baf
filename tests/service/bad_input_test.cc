// Every malformed submission gets the status code that says what to fix,
// and mgclient maps it to its documented exit code.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "tests/service/harness.h"
#include "tests/service/reason_matcher.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

constexpr int kSize = 32;
constexpr int kMaxImages = 4;
constexpr int kMaxBytes = 200'000;   // a 32^2 capture is a few KB
constexpr int kMaxPixels = 64 * 64;  // a 65x65 photo is over

class BadInput : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = MakeTempDir("mg-bad-");
    WriteSyntheticCapture(root_ + "/capture", 3, kSize);
    server_ = new ServerProcess(
        root_ + "/data", {"--max-images", std::to_string(kMaxImages),
                          "--max-upload-bytes", std::to_string(kMaxBytes),
                          "--max-pixels", std::to_string(kMaxPixels)});
    ASSERT_TRUE(server_->Start()) << server_->log_path();
  }
  static void TearDownTestSuite() {
    delete server_;
    RemoveTree(root_);
  }
  // Submits `files` as a registered per-pixel capture.
  grpc::Status Submit(const std::map<std::string, std::string>& files,
                      pb::JobOptions options = PerPixel(5, kSize)) {
    auto stub = server_->Stub();
    pb::SubmitHeader header;
    *header.mutable_options() = options;
    pb::Job job;
    return SubmitFiles(stub.get(), header, files, &job);
  }
  static std::map<std::string, std::string> Good() {
    return ReadFolder(root_ + "/capture");
  }
  static inline std::string root_;
  static inline ServerProcess* server_ = nullptr;
};

// One server for every case: each case is a mutation of a good capture
// and the code (and the word of the message) it must produce.
TEST_F(BadInput, EveryBadCaptureGetsItsCode) {
  using Files = std::map<std::string, std::string>;
  WriteSyntheticCapture(root_ + "/other", 3, kSize * 2);
  WriteSyntheticCapture(root_ + "/big", 3, 65);
  struct Case {
    const char* name;
    std::function<Files()> files;
    grpc::StatusCode code;
    const char* message;  // must appear in the error message (OK: none)
    const char* reason;   // ErrorInfo.reason (OK: none)
  };
  const std::vector<Case> cases = {
      {"good capture", [] { return Good(); }, grpc::StatusCode::OK, "", ""},
      {"corrupt image",
       [] {
         Files f = Good();
         f["01.png"] = "this is not a png at all";
         return f;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "01.png", "INVALID_CAPTURE"},
      {"truncated PNG body (header intact)",
       [] {
         Files f = Good();
         f["01.png"].resize(f["01.png"].size() / 2);
         return f;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "01.png", "INVALID_CAPTURE"},
      {"zero images",
       [] {
         Files f = Good();
         for (const char* n : {"00.png", "01.png", "02.png"}) f.erase(n);
         return f;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "no images", "INVALID_CAPTURE"},
      {"too many images",
       [] {
         Files f = Good();
         for (int i = 3; i <= kMaxImages; ++i) {
           f["0" + std::to_string(i) + ".png"] = f["00.png"];
         }
         return f;
       },
       grpc::StatusCode::RESOURCE_EXHAUSTED, "--max-images", "TOO_MANY_IMAGES"},
      {"mismatched sizes",
       [] {
         Files f = Good();
         f["02.png"] = ReadFolder(root_ + "/other")["02.png"];
         return f;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "same size", "INVALID_CAPTURE"},
      {"too many pixels", [] { return ReadFolder(root_ + "/big"); },
       grpc::StatusCode::RESOURCE_EXHAUSTED, "--max-pixels", "PIXELS_TOO_MANY"},
      {"oversized upload (declared size alone is over the limit)",
       [] {
         Files f = Good();
         f["00.png"] += std::string(kMaxBytes, '\0');
         return f;
       },
       grpc::StatusCode::RESOURCE_EXHAUSTED, "--max-upload-bytes",
       "UPLOAD_TOO_LARGE"},
      {"missing calibration",
       [] {
         Files f = Good();
         f.erase("light_pos.txt");
         return f;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "light_pos.txt", "INVALID_CAPTURE"},
      {"calibration rows do not match the photos",
       [] {
         Files f = Good();
         f["camera_pos.txt"] = "0,0,17\n";  // one camera, three photos
         return f;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "camera_pos.txt", "INVALID_CAPTURE"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    grpc::Status s = Submit(c.files());
    EXPECT_EQ(s.error_code(), c.code) << s.error_message();
    if (c.code == grpc::StatusCode::OK) {
      EXPECT_EQ(s.error_message(), "");
    } else {
      ASSERT_NE(std::string(c.message), "");
      EXPECT_NE(s.error_message().find(c.message), std::string::npos)
          << s.error_message();
      EXPECT_THAT(s, HasReason(c.reason)) << s.error_message();
    }
  }
}

TEST_F(BadInput, MaterialGanWithoutModel) {
  pb::JobOptions o;
  o.set_method(pb::MATERIALGAN);
  const grpc::Status s = Submit(Good(), o);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(s, HasReason("MODEL_MISSING"));
}

TEST_F(BadInput, ImpossibleOptions) {
  pb::JobOptions o = PerPixel(5, 48);  // not a power of two
  const grpc::Status s = Submit(Good(), o);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s, HasReason("INVALID_ARGUMENT"));
  const auto violations = client::ErrorDetailsOf(s).field_violations;
  ASSERT_EQ(violations.size(), 1u);
  EXPECT_EQ(violations[0].first, "options.working_resolution");
  EXPECT_EQ(violations[0].second, s.error_message());
}

TEST_F(BadInput, ChunkBeyondDeclaredSize) {
  auto stub = server_->Stub();
  pb::SubmitHeader header;
  *header.mutable_options() = PerPixel(5, kSize);
  auto files = Good();
  for (const auto& [name, bytes] : files) {
    pb::FileInfo* f = header.add_files();
    f->set_name(name);
    // Declares one byte less than it sends for 00.png.
    f->set_size(static_cast<int64_t>(bytes.size()) - (name == "00.png"));
  }
  pb::Job job;
  const grpc::Status s = SubmitFiles(stub.get(), header, files, &job);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s, HasReason("INVALID_ARGUMENT"));
}

TEST_F(BadInput, ClientExitCodes) {
  fs::create_directories(root_ + "/broken");
  for (const auto& [name, bytes] : Good()) {
    std::ofstream(root_ + "/broken/" + name, std::ios::binary)
        << (name == "00.png" ? std::string("garbage") : bytes);
  }
  ClientResult r = RunClient({"--server", server_->address(), "submit",
                              root_ + "/broken", "--method", "perpixel"});
  EXPECT_EQ(r.exit_code, 4) << r.err;  // rejected
  EXPECT_NE(r.err.find("INVALID_ARGUMENT"), std::string::npos) << r.err;
  // A malformed id is rejected before any look-up; a well-formed one that
  // names no job is not found.
  EXPECT_EQ(
      RunClient({"--server", server_->address(), "get", "nope"}).exit_code, 4);
  EXPECT_EQ(
      RunClient({"--server", server_->address(), "get", std::string(32, '0')})
          .exit_code,
      6);
  EXPECT_EQ(RunClient({"--server", server_->address(), "bogus"}).exit_code, 2);
}

}  // namespace
}  // namespace mg::testing
