// EventHub: late subscribers get the history first; a watcher that never
// reads neither blocks Publish nor loses the terminal state.
#include "server/events/event_hub.h"

#include <gtest/gtest.h>

#include <chrono>
#include <future>
#include <memory>
#include <thread>

namespace mg::server {
namespace {

pb::JobEvent Progress(int iteration) {
  pb::JobEvent e;
  e.set_kind(pb::PROGRESS);
  e.set_iteration(iteration);
  return e;
}

pb::JobEvent State(pb::JobState s) {
  pb::JobEvent e;
  e.set_kind(pb::STATE);
  e.set_state(s);
  return e;
}

TEST(EventHub, LateSubscriberGetsHistoryThenLive) {
  EventHub hub;
  hub.Publish("j", State(pb::QUEUED));
  hub.Publish("j", Progress(1));
  auto sub = hub.Subscribe("j");
  ASSERT_NE(sub, nullptr);
  hub.Publish("j", State(pb::SUCCEEDED));
  pb::JobEvent e;
  std::vector<int64_t> seqs;
  while (sub->Next(&e, std::chrono::milliseconds(100)) ==
         Subscription::Result::kEvent) {
    seqs.push_back(e.seq());
  }
  EXPECT_EQ(seqs, (std::vector<int64_t>{1, 2, 3}));
  EXPECT_EQ(e.state(), pb::SUCCEEDED);
  // Nothing is published after the terminal state.
  hub.Publish("j", Progress(2));
  auto late = hub.Subscribe("j");
  int n = 0;
  while (late->Next(&e, std::chrono::milliseconds(10)) ==
         Subscription::Result::kEvent) {
    ++n;
  }
  EXPECT_EQ(n, 3);
  EXPECT_EQ(hub.Subscribe("unknown"), nullptr);
}

TEST(EventHub, SlowWatcherDropsProgressButNeverBlocks) {
  // Shared with the publishing thread, which outlives a failed wait.
  auto owner = std::make_shared<EventHub>();
  EventHub& hub = *owner;
  auto stalled = hub.Subscribe("j");  // unknown yet: nothing to watch
  EXPECT_EQ(stalled, nullptr);
  hub.Publish("j", State(pb::RUNNING));
  stalled = hub.Subscribe("j");
  constexpr int kEvents = 50'000;  // far over any queue bound
  // A publisher blocked on the full queue never finishes; the bound is a
  // hang detector, far above any loaded machine's time for the loop.
  auto published = std::make_shared<std::promise<void>>();
  auto done = published->get_future();
  std::thread([owner, published] {
    EventHub& hub = *owner;
    for (int i = 1; i <= kEvents; ++i) hub.Publish("j", Progress(i));
    hub.Publish("j", State(pb::CANCELLED));
    published->set_value();
  }).detach();
  ASSERT_EQ(done.wait_for(std::chrono::seconds(120)), std::future_status::ready)
      << "Publish blocked on a subscriber that never reads";
  pb::JobEvent e, last;
  int received = 0;
  while (stalled->Next(&e, std::chrono::milliseconds(10)) ==
         Subscription::Result::kEvent) {
    last = e;
    ++received;
  }
  EXPECT_GT(stalled->dropped(), 0);
  EXPECT_EQ(received + stalled->dropped(), kEvents + 2);
  EXPECT_EQ(last.kind(), pb::STATE);
  EXPECT_EQ(last.state(), pb::CANCELLED);
}

}  // namespace
}  // namespace mg::server
