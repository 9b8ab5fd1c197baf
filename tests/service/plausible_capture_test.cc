// Plausible calibration (issue 25, item 4): finite but absurd camera and
// light distances and light powers are refused with the file, line and
// range; refusals name the client's files, never the server's folders.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/io/capture_io.h"
#include "tests/service/harness.h"
#include "tests/service/reason_matcher.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using Files = std::map<std::string, std::string>;

class PlausibleCapture : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = MakeTempDir("mg-plausible-");
    WriteSyntheticCapture(root_ + "/capture", 3, 32);
    server_ = new ServerProcess(root_ + "/data");
    ASSERT_TRUE(server_->Start()) << server_->log_path();
  }
  static void TearDownTestSuite() {
    delete server_;
    RemoveTree(root_);
  }
  static grpc::Status Submit(const Files& files, pb::Job* job) {
    pb::SubmitHeader h;
    *h.mutable_options() = PerPixel(2, 32);
    return SubmitFiles(server_->Stub().get(), h, files, job);
  }
  static Files With(const std::string& name, const std::string& text) {
    Files f = ReadFolder(root_ + "/capture");
    f[name] = text;
    return f;
  }
  static inline std::string root_;
  static inline ServerProcess* server_ = nullptr;
};

TEST_F(PlausibleCapture, AbsurdCalibrationIsRefusedNamingFileAndRange) {
  struct Case {
    std::string file, text, message;
  };
  const std::vector<Case> cases = {
      {"camera_pos.txt", "0,0,17\n0,0,1e308\n0,0,17\n",
       "camera_pos.txt line 2: the camera is 1e+308 cm"},
      {"camera_pos.txt", "0,0,17\n0,0,0.01\n0,0,17\n",
       "camera_pos.txt line 2: the camera is 0.01 cm"},
      {"light_pos.txt", "0,0,17\n0,0,17\n5000,0,17\n",
       "light_pos.txt line 3: the light is"},
      {"light_power.txt", "1500,1e9,1500\n", "light_power.txt line 1"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file + " " + c.text);
    pb::Job job;
    grpc::Status s = Submit(With(c.file, c.text), &job);
    EXPECT_THAT(
        s, IsRefusal(grpc::StatusCode::INVALID_ARGUMENT, "INVALID_CAPTURE"));
    EXPECT_THAT(s.error_message(), HasSubstr(c.message));
  }
  // The edges of the documented ranges are accepted.
  pb::Job job;
  grpc::Status s = Submit(With("light_power.txt", "1e7,1e7,1e7\n"), &job);
  EXPECT_TRUE(s.ok()) << s.error_message();
  s = Submit(With("camera_pos.txt", "0,0,999\n0,0,1\n0,0,17\n"), &job);
  EXPECT_TRUE(s.ok()) << s.error_message();
}

TEST_F(PlausibleCapture, RefusalsNameFilesAsTheClientSentThem) {
  pb::Job job;
  // A PNG whose header reads but whose pixels do not: decoded at submit.
  const std::string photo = ReadFolder(root_ + "/capture").at("01.png");
  grpc::Status s =
      Submit(With("01.png", photo.substr(0, photo.size() / 2)), &job);
  EXPECT_THAT(s,
              IsRefusal(grpc::StatusCode::INVALID_ARGUMENT, "INVALID_CAPTURE"));
  EXPECT_THAT(s.error_message(), HasSubstr("01.png"));
  EXPECT_THAT(s.error_message(), Not(HasSubstr(server_->data_dir())));
  EXPECT_THAT(s.error_message(), Not(HasSubstr("staging")));
}

}  // namespace
}  // namespace mg::testing
