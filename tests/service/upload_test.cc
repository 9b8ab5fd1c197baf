// Photos larger than one upload chunk (1 MiB) arrive whole, from disk through
// mgclient and from memory through client::UploadBytes.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "tests/service/harness.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

TEST(Upload, FilesOfSeveralChunksArriveWhole) {
  const std::string root = MakeTempDir("mg-upload-");
  const std::string capture = root + "/capture";
  WriteSyntheticCapture(capture, 3, 32);
  // Noise does not compress: each PNG holds more than 1 MiB.
  cv::Mat noise(700, 700, CV_8UC3);
  int64_t total = 0;
  for (const char* name : {"/00.png", "/01.png", "/02.png"}) {
    cv::randu(noise, 0, 256);
    ASSERT_TRUE(cv::imwrite(capture + name, noise));
    ASSERT_GT(fs::file_size(capture + name), 1u << 20);
  }
  for (const auto& e : fs::directory_iterator(capture)) {
    total += static_cast<int64_t>(e.file_size());
  }
  ServerProcess server(root + "/data");
  ASSERT_TRUE(server.Start()) << server.log_path();

  ClientResult r = RunClient({"--server", server.address(), "--json", "submit",
                              capture, "--method", "perpixel", "--iterations",
                              "1", "--resolution", "32"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Protobuf's JSON writes int64 as a string.
  EXPECT_EQ(nlohmann::json::parse(r.out).at("input_bytes"),
            std::to_string(total));

  auto stub = server.Stub();
  pb::Job job;
  grpc::Status s = SubmitCapture(stub.get(), capture, PerPixel(1, 32), &job);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(job.input_bytes(), total);
  RemoveTree(root);
}

}  // namespace
}  // namespace mg::testing
