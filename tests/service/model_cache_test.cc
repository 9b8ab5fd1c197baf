// The result cache across a model upgrade: materialgan results are keyed by
// the model's files, per-pixel results (which never touch the model) not.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <memory>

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

// Two different tiny models in root/a and root/b, and a 3-view capture.
void MakeModelsAndCapture(const std::string& root,
                          std::map<std::string, std::string>* files) {
  ASSERT_TRUE(MakeTinyModel(root + "/a", 7)) << root << "/a.log";
  ASSERT_TRUE(MakeTinyModel(root + "/b", 8)) << root << "/b.log";
  WriteSyntheticCapture(root + "/capture", 3, 32);
  *files = ReadFolder(root + "/capture");
}

pb::SubmitHeader MaterialGanHeader() {
  pb::SubmitHeader gan;
  gan.mutable_options()->set_method(pb::MATERIALGAN);
  gan.mutable_options()->set_init(pb::MEAN);  // one start, a few steps
  gan.mutable_options()->set_iterations(2);
  return gan;
}

TEST(ModelCache, UpgradedModelRunsAgainPerPixelStaysCached) {
  const std::string root = MakeTempDir("mg-model-cache-");
  std::map<std::string, std::string> files;
  ASSERT_NO_FATAL_FAILURE(MakeModelsAndCapture(root, &files));
  const pb::SubmitHeader gan = MaterialGanHeader();
  pb::SubmitHeader pixel;
  *pixel.mutable_options() = PerPixel(2, 32);
  const std::string data = root + "/data";

  pb::Job job;
  {
    ServerProcess server(data, {"--model", root + "/a"});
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
  ServerProcess upgraded(data, {"--model", root + "/b"});
  ASSERT_TRUE(upgraded.Start()) << upgraded.log_path();
  ASSERT_NO_FATAL_FAILURE(RunToSuccess(upgraded, gan, files, &job));
  EXPECT_FALSE(job.from_cache()) << "served the old model's result";
  ASSERT_NO_FATAL_FAILURE(RunToSuccess(upgraded, pixel, files, &job));
  EXPECT_TRUE(job.from_cache());
  RemoveTree(root);
}

void Cancel(const ServerProcess& server, const std::string& id) {
  auto stub = server.Stub();
  auto ctx = Context();
  pb::CancelJobRequest req;
  req.set_id(id);
  pb::Job job;
  ASSERT_TRUE(stub->CancelJob(ctx.get(), req, &job).ok());
}

TEST(ModelCache, AJobIsCachedUnderTheModelThatRanIt) {
  const std::string root = MakeTempDir("mg-model-rekey-");
  std::map<std::string, std::string> files;
  ASSERT_NO_FATAL_FAILURE(MakeModelsAndCapture(root, &files));
  const pb::SubmitHeader gan = MaterialGanHeader();
  pb::SubmitHeader blocker;  // holds the only worker so the job stays queued
  *blocker.mutable_options() = PerPixel(1000000, 32);
  const std::string data = root + "/data";
  auto on = [&](const std::string& model) {
    return std::make_unique<ServerProcess>(
        data, std::vector<std::string>{"--model", root + "/" + model,
                                       "--workers", "1"});
  };

  pb::Job block, queued;
  {
    auto a = on("a");
    ASSERT_TRUE(a->Start()) << a->log_path();
    auto stub = a->Stub();
    ASSERT_TRUE(SubmitFiles(stub.get(), blocker, files, &block).ok());
    ASSERT_TRUE(WaitForState(stub.get(), block.id(), pb::RUNNING, 60));
    ASSERT_TRUE(SubmitFiles(stub.get(), gan, files, &queued).ok());
    ASSERT_EQ(a->Terminate(), 0);
  }
  {
    // Model b runs the job that was submitted under model a.
    auto b = on("b");
    ASSERT_TRUE(b->Start()) << b->log_path();
    ASSERT_NO_FATAL_FAILURE(Cancel(*b, block.id()));
    auto stub = b->Stub();
    pb::Job last;
    ASSERT_TRUE(
        WaitForState(stub.get(), queued.id(), pb::SUCCEEDED, 120, &last))
        << pb::JobState_Name(last.state()) << " " << b->log_path();
    ASSERT_EQ(b->Terminate(), 0);
  }
  pb::Job job;
  {
    auto a = on("a");
    ASSERT_TRUE(a->Start()) << a->log_path();
    ASSERT_NO_FATAL_FAILURE(RunToSuccess(*a, gan, files, &job));
    EXPECT_FALSE(job.from_cache()) << "served model b's result under model a";
    ASSERT_EQ(a->Terminate(), 0);
  }
  auto b = on("b");
  ASSERT_TRUE(b->Start()) << b->log_path();
  ASSERT_NO_FATAL_FAILURE(RunToSuccess(*b, gan, files, &job));
  EXPECT_TRUE(job.from_cache());
  RemoveTree(root);
}

}  // namespace
}  // namespace mg::testing
