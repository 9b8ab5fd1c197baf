// A queued job's place and ETA through GetJob: behind a running job and
// other queued ones, it counts what runs ahead of it.
#include <gtest/gtest.h>

#include "tests/service/harness.h"

namespace mg::testing {
namespace {

constexpr int kEndless = 1'000'000;  // running until cancelled
constexpr int kQueued = 400;         // iterations of each job behind it

pb::Job Get(pb::MaterialGan::Stub* stub, const std::string& id) {
  auto ctx = Context();
  pb::GetJobRequest req;
  req.set_id(id);
  pb::Job job;
  EXPECT_TRUE(stub->GetJob(ctx.get(), req, &job).ok());
  return job;
}

TEST(QueueEta, QueuedJobsCountTheRunningJobAndThoseAheadInOrder) {
  const std::string root = MakeTempDir("mg-queue-eta-");
  WriteSyntheticCapture(root + "/capture", 3, 32);
  // The running job waits after decoding, without steps: its estimate stays
  // the plan's, so ETAs read one call apart compare exactly (a stepping
  // job's learned estimate moves between calls).
  ScopedFault stall("stall");
  ServerProcess server(root + "/data", {"--workers", "1"});
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  auto submit = [&](int iterations, int seed) {
    pb::JobOptions options = PerPixel(iterations, 32);
    options.set_seed(seed);  // no cache answers
    pb::Job job;
    EXPECT_TRUE(
        SubmitCapture(stub.get(), root + "/capture", options, &job).ok());
    return job;
  };
  const pb::Job running = submit(kEndless, 1);
  ASSERT_TRUE(WaitForState(stub.get(), running.id(), pb::RUNNING, 30));
  std::vector<pb::Job> queued;
  for (int seed = 2; seed <= 4; ++seed) queued.push_back(submit(kQueued, seed));

  const pb::Job now = Get(stub.get(), running.id());
  ASSERT_EQ(now.state(), pb::RUNNING);
  ASSERT_GT(now.eta_seconds(), 0);
  double previous = now.eta_seconds();
  for (size_t i = 0; i < queued.size(); ++i) {
    SCOPED_TRACE("queued job " + std::to_string(i));
    const pb::Job q = Get(stub.get(), queued[i].id());
    ASSERT_EQ(q.state(), pb::QUEUED);
    EXPECT_EQ(q.queue_position(), static_cast<int>(i));
    // It starts after everything ahead ends: the running job's rest, then
    // each job queued before it, one worker.
    EXPECT_GT(q.eta_seconds(), previous);
    previous = q.eta_seconds();
  }
  queued.push_back(running);
  for (const pb::Job& j : queued) {
    auto ctx = Context();
    pb::CancelJobRequest req;
    req.set_id(j.id());
    pb::Job ignored;
    EXPECT_TRUE(stub->CancelJob(ctx.get(), req, &ignored).ok());
  }
  RemoveTree(root);
}

}  // namespace
}  // namespace mg::testing
