// Every SUCCEEDED job carries a relit preview.png (512^2) at the top of its
// results, also in a final_only download; turntable_frames adds
// turntable.mp4.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <vector>

#include "tests/service/harness.h"
#include "tests/service/job_results.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

cv::Mat Decode(const std::string& bytes) {
  return cv::imdecode(std::vector<uchar>(bytes.begin(), bytes.end()),
                      cv::IMREAD_COLOR);
}

TEST(RelitPreview, SucceededJobDownloadsPreviewAndTurntable) {
  const std::string root = MakeTempDir("mg-preview-");
  WriteSyntheticCapture(root + "/capture", 3, 32);
  // The default size (the harness shrinks it for every other test).
  ServerProcess server(root + "/data", {"--preview-resolution", "512"});
  ASSERT_TRUE(server.Start()) << "see " << server.log_path();
  auto stub = server.Stub();
  const auto files = ReadFolder(root + "/capture");

  pb::SubmitHeader plain;
  *plain.mutable_options() = PerPixel(2, 32);
  pb::Job job;
  ASSERT_TRUE(SubmitFiles(stub.get(), plain, files, &job).ok());
  ASSERT_TRUE(WaitForState(stub.get(), job.id(), pb::SUCCEEDED, 120))
      << "see " << server.log_path();
  std::map<std::string, std::string> results;
  ASSERT_TRUE(DownloadAll(stub.get(), job.id(), &results).ok());
  ASSERT_TRUE(results.count("preview.png")) << "no preview.png";
  const cv::Mat preview = Decode(results.at("preview.png"));
  ASSERT_FALSE(preview.empty()) << "preview.png does not decode";
  EXPECT_EQ(preview.cols, 512);
  EXPECT_EQ(preview.rows, 512);
  cv::Scalar mean, spread;
  cv::meanStdDev(preview, mean, spread);
  EXPECT_GT(spread[1], 5.0) << "preview.png is flat: no square drawn";
  EXPECT_FALSE(results.count("turntable.mp4")) << "not asked for";

  // final_only: the top-level files, preview.png among them.
  auto ctx = Context();
  pb::DownloadResultsRequest req;
  req.set_id(job.id());
  req.set_final_only(true);
  auto reader = stub->DownloadResults(ctx.get(), req);
  std::map<std::string, std::string> final_files;
  for (pb::FileChunk chunk; reader->Read(&chunk);) {
    final_files[chunk.name()] += chunk.data();
  }
  ASSERT_TRUE(reader->Finish().ok());
  EXPECT_EQ(final_files.at("preview.png"), results.at("preview.png"));

  pb::SubmitHeader turning = plain;
  turning.mutable_options()->set_turntable_frames(2);
  turning.mutable_options()->set_seed(7);  // not answered from the cache
  ASSERT_TRUE(SubmitFiles(stub.get(), turning, files, &job).ok());
  ASSERT_TRUE(WaitForState(stub.get(), job.id(), pb::SUCCEEDED, 120))
      << "see " << server.log_path();
  ASSERT_TRUE(DownloadAll(stub.get(), job.id(), &results).ok());
  ASSERT_TRUE(results.count("turntable.mp4")) << "no turntable.mp4";
  const std::string video = root + "/turntable.mp4";
  WriteFiles(root, {{"turntable.mp4", results.at("turntable.mp4")}});
  cv::VideoCapture capture(video);
  ASSERT_TRUE(capture.isOpened());
  int frames = 0;
  for (cv::Mat f; capture.read(f); ++frames) ASSERT_EQ(f.cols, 512);
  EXPECT_EQ(frames, 2);
  RemoveTree(root);
}

}  // namespace
}  // namespace mg::testing
