// EventHub: late subscribers get the history first; a watcher that never
// reads neither blocks Publish nor loses the terminal state.
#include "server/events/event_hub.h"

#include <gtest/gtest.h>

#include <chrono>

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
  EventHub hub;
  auto stalled = hub.Subscribe("j");  // unknown yet: nothing to watch
  EXPECT_EQ(stalled, nullptr);
  hub.Publish("j", State(pb::RUNNING));
  stalled = hub.Subscribe("j");
  const int kEvents = 50'000;  // far over any queue bound
  auto t0 = std::chrono::steady_clock::now();
  for (int i = 1; i <= kEvents; ++i) hub.Publish("j", Progress(i));
  hub.Publish("j", State(pb::CANCELLED));
  double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  EXPECT_LT(seconds, 5.0);  // a blocked publisher would never return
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
