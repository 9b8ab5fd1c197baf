// Hand-held photos of the AprilTag frame, registered by the server: a set
// of synthetic photos with known cameras succeeds and reports its
// registration; photos without the frame end the job FAILED with the
// registration error code, and mgclient says so in its exit code.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "tests/registration/synthetic_capture.h"
#include "tests/service/harness.h"
#include "tests/service/job_results.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

class RawPhotos : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = MakeTempDir("mg-raw-");
    server_ = new ServerProcess(root_ + "/data", {"--workers", "1"});
    ASSERT_TRUE(server_->Start()) << server_->log_path();
  }
  static void TearDownTestSuite() {
    delete server_;
    RemoveTree(root_);
  }
  static pb::SubmitHeader RawHeader(const SyntheticScene& scene) {
    pb::SubmitHeader header;
    *header.mutable_options() = PerPixel(3, 32);
    header.mutable_options()->add_refine_resolutions(0);  // maps stay 32²
    header.mutable_raw_photos()->set_frame_size_cm(scene.size_cm);
    header.mutable_raw_photos()->set_frame_depth_cm(scene.depth_cm);
    return header;
  }
  static inline std::string root_;
  static inline ServerProcess* server_ = nullptr;
};

TEST_F(RawPhotos, SyntheticFramePhotosAreRegisteredAndFitted) {
  const SyntheticScene scene = TestScene();
  const std::string dir = root_ + "/photos";
  fs::create_directories(dir);
  const auto views = PatternViews(4);
  for (size_t i = 0; i < views.size(); ++i)
    WritePhoto(dir, "0" + std::to_string(i) + ".png", scene, views[i]);
  auto stub = server_->Stub();
  pb::Job job;
  grpc::Status s =
      SubmitFiles(stub.get(), RawHeader(scene), ReadFolder(dir), &job);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_TRUE(job.raw_photos());
  // Watched while it runs: a finished job's archive keeps no PROGRESS.
  const auto events = WatchAll(stub.get(), job.id());
  pb::Job last;
  ASSERT_TRUE(WaitForState(stub.get(), job.id(), pb::SUCCEEDED, 120, &last))
      << pb::JobState_Name(last.state()) << " " << last.error() << "\n"
      << server_->log_path();
  bool registered = false;
  for (const auto& e : events) registered |= e.stage() == "register";
  EXPECT_TRUE(registered) << "no register stage in the job's events";
  EXPECT_EQ(StepEvents(events, "optimise").size(), 3u);

  std::map<std::string, std::string> files;
  ASSERT_TRUE(DownloadAll(stub.get(), job.id(), &files).ok());
  ASSERT_TRUE(files.count("registration.json"));
  const auto report = nlohmann::json::parse(files.at("registration.json"));
  ASSERT_EQ(report.at("photos").size(), views.size());
  for (const auto& photo : report.at("photos")) {
    EXPECT_TRUE(photo.at("used").get<bool>()) << photo.dump();
    EXPECT_EQ(photo.at("tags_found"), 16) << photo.dump();
  }
  const std::string out = root_ + "/raw-result";
  WriteFiles(out, files);
  const torch::Tensor maps = ResultMaps(out);
  ASSERT_TRUE(maps.defined());
  EXPECT_EQ(maps.size(-1), 32);
  EXPECT_TRUE(torch::isfinite(maps).all().item<bool>());
}

TEST_F(RawPhotos, PhotosWithoutTheFrameEndFailedWithARegistrationError) {
  const std::string dir = root_ + "/no-frame";
  WriteSyntheticCapture(dir, 3, 64);  // smooth gradients, no tags
  for (const char* text :
       {"camera_pos.txt", "light_pos.txt", "image_size.txt", "light_power.txt"})
    fs::remove(fs::path(dir) / text);
  auto stub = server_->Stub();
  pb::Job job;
  grpc::Status s =
      SubmitFiles(stub.get(), RawHeader(TestScene()), ReadFolder(dir), &job);
  ASSERT_TRUE(s.ok()) << s.error_message();
  const auto events = WatchAll(stub.get(), job.id());  // live, as above
  pb::Job last;
  ASSERT_TRUE(WaitForState(stub.get(), job.id(), pb::FAILED, 60, &last))
      << pb::JobState_Name(last.state()) << "\n"
      << server_->log_path();
  EXPECT_EQ(last.error_code(), pb::JOB_ERROR_REGISTRATION)
      << pb::JobErrorCode_Name(last.error_code()) << " " << last.error();
  EXPECT_FALSE(last.error().empty());
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().state(), pb::FAILED);
  bool registering = false;
  for (const auto& e : events) registering |= e.stage() == "register";
  EXPECT_TRUE(registering) << "it failed before it tried to register";
  EXPECT_TRUE(StepEvents(events, "optimise").empty());
  ClientResult w =
      RunClient({"--server", server_->address(), "watch", job.id()});
  EXPECT_EQ(w.exit_code, 8) << w.err;  // kExitJobFailed
}

}  // namespace
}  // namespace mg::testing
