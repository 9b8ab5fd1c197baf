// UploadGate: slots per tenant and in all, staged bytes, and the idle clock
// that cancels a silent upload stream once.
#include "server/upload/upload_gate.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "server/util/error_reason.h"

namespace mg::server {
namespace {

TEST(UploadGate, CountsSlotsAndBytes) {
  UploadGate::Limits limits;
  limits.max_uploads = 3;
  limits.tenant_max_uploads = 2;
  limits.max_staging_bytes = 100;
  UploadGate gate(limits);
  auto a = gate.Watch([] {}), b = gate.Watch([] {}), c = gate.Watch([] {});
  ASSERT_TRUE(gate.Reserve(a.get(), "t1", 10).ok());
  ASSERT_TRUE(gate.Reserve(b.get(), "t1", 10).ok());
  Status s = gate.Reserve(c.get(), "t1", 10);
  EXPECT_EQ(s.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(s.message().find("--tenant-max-uploads"), std::string::npos);
  EXPECT_EQ(DetailOf(s).reason, Reason::kTenantUploadsBusy);
  s = gate.Reserve(c.get(), "t2", 81);
  EXPECT_NE(s.message().find("--max-staging-bytes"), std::string::npos);
  EXPECT_EQ(DetailOf(s).reason, Reason::kStagingFull);
  ASSERT_TRUE(gate.Reserve(c.get(), "t2", 80).ok());
  auto d = gate.Watch([] {});
  EXPECT_NE(gate.Reserve(d.get(), "t3", 0).message().find("--max-uploads"),
            std::string::npos);
  a.reset();  // gives back its slot and bytes
  EXPECT_TRUE(gate.Reserve(d.get(), "t1", 10).ok());
}

TEST(UploadGate, CancelsIdleStreamsOnly) {
  UploadGate::Limits limits;
  limits.idle_timeout_s = 0.2;
  UploadGate gate(limits);
  std::atomic<int> idle_cancels{0}, busy_cancels{0}, done_cancels{0};
  auto idle = gate.Watch([&] { ++idle_cancels; });
  auto busy = gate.Watch([&] { ++busy_cancels; });
  auto done = gate.Watch([&] { ++done_cancels; });
  done->Received();
  for (int i = 0; i < 10; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(60));
    busy->Touch();
  }
  EXPECT_EQ(idle_cancels.load(), 1);  // once, however long it stays idle
  EXPECT_TRUE(idle->timed_out());
  EXPECT_EQ(busy_cancels.load(), 0);
  EXPECT_EQ(done_cancels.load(), 0);
}

}  // namespace
}  // namespace mg::server
