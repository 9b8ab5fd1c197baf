// A WatchJob stream that carries no event for --watch-heartbeat-seconds gets
// EVENT_KIND_HEARTBEAT events, numbered as the last real event so that a
// watcher resuming after one misses nothing.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>

#include "tests/service/harness.h"

namespace mg::testing {
namespace {

constexpr int kEndless = 1'000'000;

TEST(WatchHeartbeat, AQuietStreamGetsHeartbeats) {
  const std::string root = MakeTempDir("mg-heartbeat-");
  WriteSyntheticCapture(root + "/capture", 3, 32);
  ServerProcess server(root + "/data",
                       {"--workers", "1", "--watch-heartbeat-seconds", "0.3"});
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  pb::Job running, queued;
  ASSERT_TRUE(SubmitCapture(stub.get(), root + "/capture",
                            PerPixel(kEndless, 32), &running)
                  .ok());
  ASSERT_TRUE(WaitForState(stub.get(), running.id(), pb::RUNNING, 30));
  pb::JobOptions second = PerPixel(3, 32);
  second.set_seed(2);
  ASSERT_TRUE(
      SubmitCapture(stub.get(), root + "/capture", second, &queued).ok());

  // The queued job's stream is quiet behind the endless one.
  auto ctx = Context();
  ctx->set_deadline(std::chrono::system_clock::now() +
                    std::chrono::milliseconds(2000));
  pb::WatchJobRequest req;
  req.set_id(queued.id());
  auto reader = stub->WatchJob(ctx.get(), req);
  pb::JobEvent e;
  int64_t last_seq = 0, last_beat_ms = 0;
  int beats = 0, events = 0;
  while (reader->Read(&e)) {
    EXPECT_EQ(e.job_id(), queued.id());
    if (e.kind() != pb::EVENT_KIND_HEARTBEAT) {
      ++events;
      last_seq = e.seq();
      continue;
    }
    ++beats;
    EXPECT_EQ(e.seq(), last_seq) << "a heartbeat is numbered as the last event";
    if (last_beat_ms > 0) {
      EXPECT_GE(e.unix_ms() - last_beat_ms, 250) << "heartbeats too close";
    }
    last_beat_ms = e.unix_ms();
  }
  reader->Finish();
  EXPECT_GE(events, 1) << "the queued state comes first";
  EXPECT_GE(last_seq, 1);
  EXPECT_GE(beats, 2) << "2 s of silence at 0.3 s per heartbeat";
  EXPECT_LE(beats, 8);

  for (const pb::Job& j : {running, queued}) {
    auto cancel_ctx = Context();
    pb::CancelJobRequest cancel;
    cancel.set_id(j.id());
    pb::Job ignored;
    EXPECT_TRUE(stub->CancelJob(cancel_ctx.get(), cancel, &ignored).ok());
  }
  RemoveTree(root);
}

}  // namespace
}  // namespace mg::testing
