// The result cache across a model upgrade: materialgan results are keyed by
// the model's files, per-pixel results (which never touch the model) not.
#include <gtest/gtest.h>

#include <filesystem>

#include "tests/service/harness.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

// Submits and waits for success; `job` is the submission's reply, which
// says whether the cache answered it.
void RunToSuccess(const ServerProcess& server, const pb::SubmitHeader& header,
                  const std::map<std::string, std::string>& files,
                  pb::Job* job) {
  auto stub = server.Stub();
  grpc::Status s = SubmitFiles(stub.get(), header, files, job);
  ASSERT_TRUE(s.ok()) << s.error_message();
  pb::Job last;
  ASSERT_TRUE(WaitForState(stub.get(), job->id(), pb::SUCCEEDED, 120, &last))
      << pb::JobState_Name(last.state()) << " " << last.error() << "\n"
      << server.log_path();
}

TEST(ModelCache, UpgradedModelRunsAgainPerPixelStaysCached) {
  const std::string root = MakeTempDir("mg-model-cache-");
  ASSERT_TRUE(MakeTinyModel(root + "/old", 7)) << root << "/old.log";
  ASSERT_TRUE(MakeTinyModel(root + "/new", 8)) << root << "/new.log";
  WriteSyntheticCapture(root + "/capture", 3, 32);
  const auto files = ReadFolder(root + "/capture");
  pb::SubmitHeader gan;
  gan.mutable_options()->set_method(pb::MATERIALGAN);
  gan.mutable_options()->set_init(pb::MEAN);  // one start, a few steps
  gan.mutable_options()->set_iterations(2);
  pb::SubmitHeader pixel;
  *pixel.mutable_options() = PerPixel(2, 32);
  const std::string data = root + "/data";

  pb::Job job;
  {
    ServerProcess server(data, {"--model", root + "/old"});
    ASSERT_TRUE(server.Start()) << server.log_path();
    ASSERT_NO_FATAL_FAILURE(RunToSuccess(server, gan, files, &job));
    EXPECT_FALSE(job.from_cache());
    // Same model: the cache answers, so a miss below is the model's doing.
    ASSERT_NO_FATAL_FAILURE(RunToSuccess(server, gan, files, &job));
    EXPECT_TRUE(job.from_cache());
    ASSERT_NO_FATAL_FAILURE(RunToSuccess(server, pixel, files, &job));
    EXPECT_FALSE(job.from_cache());
    ASSERT_EQ(server.Terminate(), 0);
  }
  ServerProcess upgraded(data, {"--model", root + "/new"});
  ASSERT_TRUE(upgraded.Start()) << upgraded.log_path();
  ASSERT_NO_FATAL_FAILURE(RunToSuccess(upgraded, gan, files, &job));
  EXPECT_FALSE(job.from_cache()) << "served the old model's result";
  ASSERT_NO_FATAL_FAILURE(RunToSuccess(upgraded, pixel, files, &job));
  EXPECT_TRUE(job.from_cache());
  fs::remove_all(root);
}

}  // namespace
}  // namespace mg::testing
