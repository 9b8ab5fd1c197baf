// UploadGate: slots per tenant and in all, taken from a stream's start;
// staged bytes in all and per tenant; and the idle clock that cancels a
// stream sending no bytes, once.
#include "server/upload/upload_gate.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "server/util/error_reason.h"

namespace mg::server {
namespace {

std::unique_ptr<UploadGate::Stream> OpenOk(UploadGate* gate,
                                           const std::string& tenant) {
  auto s = gate->Open(tenant, [] {});
  EXPECT_TRUE(s.ok()) << s.status().message();
  return s.ok() ? std::move(*s) : nullptr;
}

TEST(UploadGate, CountsSlotsFromTheStartAndBytes) {
  UploadGate::Limits limits;
  limits.max_uploads = 3;
  limits.tenant_max_uploads = 2;
  limits.max_staging_bytes = 100;
  limits.tenant_max_staging_bytes = 90;
  UploadGate gate(limits);
  auto a = OpenOk(&gate, "t1"), b = OpenOk(&gate, "t1");
  // A third stream of t1 is refused before it sends anything.
  auto refused = gate.Open("t1", [] {});
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kResourceExhausted);
  EXPECT_NE(refused.status().message().find("--tenant-max-uploads"),
            std::string::npos);
  EXPECT_EQ(DetailOf(refused.status()).reason, Reason::kTenantUploadsBusy);
  ASSERT_TRUE(gate.Reserve(a.get(), 10).ok());
  ASSERT_TRUE(gate.Reserve(b.get(), 10).ok());
  auto c = OpenOk(&gate, "t2");
  Status s = gate.Reserve(c.get(), 81);
  EXPECT_NE(s.message().find("--max-staging-bytes"), std::string::npos);
  EXPECT_EQ(DetailOf(s).reason, Reason::kStagingFull);
  ASSERT_TRUE(gate.Reserve(c.get(), 80).ok());
  auto d = gate.Open("t3", [] {});
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("--max-uploads"), std::string::npos);
  a.reset();  // gives back its slot and bytes
  auto e = OpenOk(&gate, "t1");
  EXPECT_TRUE(gate.Reserve(e.get(), 10).ok());
}

TEST(UploadGate, ATenantsShareLeavesStagingForOthers) {
  UploadGate::Limits limits;
  limits.max_staging_bytes = 100;
  limits.tenant_max_staging_bytes = 40;
  UploadGate gate(limits);
  auto a1 = OpenOk(&gate, "hog"), a2 = OpenOk(&gate, "hog");
  auto a3 = OpenOk(&gate, "hog");
  ASSERT_TRUE(gate.Reserve(a1.get(), 30).ok());
  Status s = gate.Reserve(a2.get(), 11);
  EXPECT_EQ(DetailOf(s).reason, Reason::kTenantStagingFull);
  EXPECT_NE(s.message().find("--tenant-max-staging-bytes"), std::string::npos);
  EXPECT_TRUE(gate.Reserve(a2.get(), 10).ok());
  auto b = OpenOk(&gate, "other");
  EXPECT_TRUE(gate.Reserve(b.get(), 40).ok());
  a1.reset();
  EXPECT_TRUE(gate.Reserve(a3.get(), 30).ok());
}

// On a clock the test moves, so that a slow machine cannot make a busy
// stream look idle; the gate's watcher reads it on its own thread.
TEST(UploadGate, CancelsStreamsThatSendNoBytes) {
  std::atomic<int64_t> now_ns{0};
  UploadGate::Limits limits;
  limits.idle_timeout_s = 0.2;
  limits.now_ns = [&] { return now_ns.load(); };
  UploadGate gate(limits);
  std::atomic<int> idle_cancels{0}, busy_cancels{0}, done_cancels{0},
      empty_cancels{0};
  auto idle = gate.Open("t", [&] { ++idle_cancels; }).value();
  auto busy = gate.Open("t", [&] { ++busy_cancels; }).value();
  auto done = gate.Open("t", [&] { ++done_cancels; }).value();
  auto empty = gate.Open("t", [&] { ++empty_cancels; }).value();
  done->Received();
  for (int i = 0; i < 10; ++i) {
    now_ns += 60'000'000;  // 60 ms between chunks, under the 200 ms timeout
    busy->Touch(1);
    empty->Touch(0);  // an empty chunk
    // The watcher looks every 50 ms (a quarter of the timeout).
    std::this_thread::sleep_for(std::chrono::milliseconds(60));
  }
  // However slowly the watcher's thread gets its turn on a loaded machine.
  for (int i = 0; i < 100 && (idle_cancels == 0 || empty_cancels == 0); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(idle_cancels.load(), 1);  // once, however long it stays idle
  EXPECT_TRUE(idle->timed_out());
  EXPECT_EQ(empty_cancels.load(), 1);
  EXPECT_EQ(busy_cancels.load(), 0);
  EXPECT_EQ(done_cancels.load(), 0);
}

}  // namespace
}  // namespace mg::server
