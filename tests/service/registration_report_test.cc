// A capture registered by mgregister carries report.json: the server checks
// it at submit with the reader the job uses (core/io/registration/
// report_json.h) and the photos it dropped come back as the summary's
// warnings, as for raw photos the server registers itself.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/service/harness.h"
#include "tests/service/reason_matcher.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kViews = 3, kSize = 32;

// One entry per used view plus one photo registration dropped.
std::string Report(int used) {
  json photos = json::array();
  for (int i = 0; i < used; ++i) {
    photos.push_back({{"file", "/phone/IMG_" + std::to_string(i) + ".jpg"},
                      {"used", true},
                      {"index", i},
                      {"tags_found", 16},
                      {"reprojection_px", 0.3}});
  }
  photos.push_back({{"file", "/phone/IMG_9.jpg"},
                    {"used", false},
                    {"reason",
                     "blur: sigma 3.1 px at the output resolution, "
                     "limit 2.00 px"},
                    {"tags_found", 16},
                    {"reprojection_px", 0.5}});
  return json{{"photos", photos}}.dump(2);
}

class RegistrationReportUpload : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = MakeTempDir("mg-report-");
    WriteSyntheticCapture(root_ + "/capture", kViews, kSize);
    server_ = new ServerProcess(root_ + "/data", {"--workers", "1"});
    ASSERT_TRUE(server_->Start()) << server_->log_path();
  }
  static void TearDownTestSuite() {
    delete server_;
    RemoveTree(root_);
  }
  static grpc::Status SubmitWithReport(const std::string& report,
                                       pb::Job* job) {
    auto files = ReadFolder(root_ + "/capture");
    files["report.json"] = report;
    pb::SubmitHeader header;
    *header.mutable_options() = PerPixel(3, kSize);
    return SubmitFiles(server_->Stub().get(), header, files, job);
  }
  static inline std::string root_;
  static inline ServerProcess* server_ = nullptr;
};

TEST_F(RegistrationReportUpload, DroppedPhotosBecomeWarnings) {
  pb::Job job;
  grpc::Status s = SubmitWithReport(Report(kViews), &job);
  ASSERT_TRUE(s.ok()) << s.error_message();
  auto stub = server_->Stub();
  pb::Job done;
  ASSERT_TRUE(WaitForState(stub.get(), job.id(), pb::SUCCEEDED, 60, &done))
      << pb::JobState_Name(done.state()) << " " << done.error();
  const json summary = json::parse(done.summary_json());
  ASSERT_TRUE(summary.contains("warnings")) << summary.dump();
  ASSERT_EQ(summary.at("warnings").size(), 1u) << summary.dump();
  EXPECT_EQ(summary.at("warnings")[0].get<std::string>(),
            "photo IMG_9.jpg dropped by registration: blur: sigma 3.1 px at "
            "the output resolution, limit 2.00 px");
}

TEST_F(RegistrationReportUpload, MalformedReportsAreRefusedAtSubmit) {
  const struct {
    std::string report, expected;
  } cases[] = {
      {"{\"photos\": [", "report.json is not valid JSON"},
      {R"({"photos": [{"file": "a", "used": "yes"}]})",
       "report.json: photos[0].used must be true or false"},
      {Report(kViews - 1), "lists 2 used photos; the capture has 3"},
      {R"({"photos": [{"file": "a\u0007", "used": false, "reason": "x"}]})",
       "photos[0].file holds a control character"},
  };
  for (const auto& c : cases) {
    pb::Job job;
    grpc::Status s = SubmitWithReport(c.report, &job);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << c.report << " -> " << s.error_message();
    EXPECT_THAT(s, HasReason("INVALID_CAPTURE")) << c.report;
    EXPECT_NE(s.error_message().find(c.expected), std::string::npos)
        << s.error_message();
  }
  // A raw-photo upload has no report to send: it is still refused there.
  auto files = ReadFolder(root_ + "/capture");
  pb::SubmitHeader raw;
  *raw.mutable_options() = PerPixel(3, kSize);
  raw.mutable_raw_photos()->set_frame_size_cm(10);
  std::map<std::string, std::string> photos = {{"00.png", files["00.png"]},
                                               {"report.json", Report(1)}};
  pb::Job job;
  grpc::Status s = SubmitFiles(server_->Stub().get(), raw, photos, &job);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s, HasReason("INVALID_CAPTURE"));
  EXPECT_NE(s.error_message().find("report.json is not accepted"),
            std::string::npos)
      << s.error_message();
}

TEST_F(RegistrationReportUpload, MgclientSendsTheReportOfAFolder) {
  const std::string dir = root_ + "/registered";
  fs::copy(root_ + "/capture", dir);
  std::ofstream(dir + "/report.json") << Report(kViews);
  ClientResult r =
      RunClient({"--server", server_->address(), "--json", "submit", dir,
                 "--method", "perpixel", "--iterations", "3", "--resolution",
                 std::to_string(kSize), "--watch"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string id =
      json::parse(r.out.substr(0, r.out.find('\n'))).at("id");
  ClientResult got =
      RunClient({"--server", server_->address(), "--json", "get", id});
  ASSERT_EQ(got.exit_code, 0) << got.err;
  const json summary =
      json::parse(json::parse(got.out).at("summary_json").get<std::string>());
  EXPECT_NE(summary.value("warnings", json::array()).dump().find("IMG_9.jpg"),
            std::string::npos)
      << summary.dump();
}

}  // namespace
}  // namespace mg::testing
