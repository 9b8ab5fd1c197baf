// Finished jobs' events leave memory for DATA/jobs/<id>/events
// (server/events/event_archive.h); late watchers replay them from there.
#include "server/events/event_archive.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "server/events/event_hub.h"
#include "tests/service/harness.h"

namespace mg::server {
namespace {

namespace fs = std::filesystem;

pb::JobEvent Event(pb::EventKind kind, pb::JobState state) {
  pb::JobEvent e;
  e.set_kind(kind);
  e.set_state(state);
  return e;
}

std::vector<pb::JobEvent> Drain(Subscription* sub) {
  std::vector<pb::JobEvent> out;
  pb::JobEvent e;
  while (sub->Next(&e, std::chrono::milliseconds(10)) ==
         Subscription::Result::kEvent) {
    out.push_back(e);
  }
  return out;
}

TEST(EventArchive, FinishedHistoryMovesToDiskAndReplays) {
  const std::string data = mg::testing::MakeTempDir("mg-events-");
  fs::create_directories(data + "/jobs/j");
  EventArchive archive(data);
  EventHub hub;
  hub.SetArchive(&archive);
  hub.Publish("j", Event(pb::STATE, pb::QUEUED));
  for (int i = 0; i < 100; ++i) {
    hub.Publish("j", Event(pb::PROGRESS, pb::RUNNING));
  }
  hub.Publish("j", Event(pb::WARNING, pb::RUNNING));
  auto live = hub.Subscribe("j");
  hub.Publish("j", Event(pb::SUMMARY, pb::SUCCEEDED));
  hub.Publish("j", Event(pb::STATE, pb::SUCCEEDED));
  EXPECT_EQ(Drain(live.get()).size(), 104u);  // the live watcher saw all

  auto late = hub.Subscribe("j");
  ASSERT_NE(late, nullptr);
  std::vector<pb::JobEvent> replay = Drain(late.get());
  ASSERT_EQ(replay.size(), 4u);  // everything but PROGRESS
  EXPECT_EQ(replay[0].seq(), 1);
  EXPECT_EQ(replay[1].kind(), pb::WARNING);
  EXPECT_EQ(replay[1].seq(), 102);
  EXPECT_EQ(replay.back().state(), pb::SUCCEEDED);
  EXPECT_EQ(replay.back().seq(), 104);
  EXPECT_EQ(replay.back().job_id(), "j");

  // Nothing is in memory any more: without the file there is no history,
  // and nothing published after the end revives the stream.
  fs::remove(data + "/jobs/j/events");
  EXPECT_EQ(hub.Subscribe("j"), nullptr);
  hub.Publish("j", Event(pb::PROGRESS, pb::RUNNING));
  EXPECT_EQ(hub.Subscribe("j"), nullptr);
  fs::remove_all(data);
}

TEST(EventArchive, DamagedFileIsNoHistory) {
  const std::string data = mg::testing::MakeTempDir("mg-events-");
  fs::create_directories(data + "/jobs/j");
  EventArchive archive(data);
  ASSERT_TRUE(archive.Write("j", {Event(pb::STATE, pb::FAILED)}).ok());
  ASSERT_EQ(archive.Read("j")->size(), 1u);
  std::ofstream(data + "/jobs/j/events", std::ios::app) << "\xff\xff\xff";
  EXPECT_FALSE(archive.Read("j").has_value());
  EXPECT_FALSE(archive.Read("absent").has_value());
  EXPECT_FALSE(archive.Write("absent", {}).ok());  // no folder, no file
  fs::remove_all(data);
}

}  // namespace
}  // namespace mg::server
