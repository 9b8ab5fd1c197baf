// Memory returned between jobs (issue 25, item 5): once its last job ends,
// the server gives back what the fast allocator kept for the job's steps
// (server/jobs/heap_release.h), so the idle resident set comes back near
// the start-up figure instead of staying at the job's peak.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <thread>

#include "tests/service/harness.h"
#include "tests/service/metrics_scrape.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

double ResidentBytes(const ServerProcess& server) {
  return MetricSample(ScrapeMetrics(server.metrics_port()),
                      "process_resident_memory_bytes");
}

TEST(MemoryReturn, IdleResidentSetComesBackAfterALargeJob) {
  const std::string root = MakeTempDir("mg-memory-");
  constexpr int kViews = 5, kSize = 512;
  WriteSyntheticCapture(root + "/capture", kViews, kSize);
  ServerProcess server(root + "/data");
  ASSERT_TRUE(server.Start()) << server.log_path();
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const double start_up = ResidentBytes(server);
  ASSERT_GT(start_up, 0);

  auto stub = server.Stub();
  pb::Job job;
  ASSERT_TRUE(
      SubmitCapture(stub.get(), root + "/capture", PerPixel(3, kSize), &job)
          .ok());
  std::atomic<bool> done{false};
  double peak = start_up;
  std::thread sampler([&] {
    while (!done) {
      peak = std::max(peak, ResidentBytes(server));
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  const bool succeeded = WaitForState(stub.get(), job.id(), pb::SUCCEEDED, 600);
  done = true;
  sampler.join();
  ASSERT_TRUE(succeeded) << server.log_path();
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const double idle = ResidentBytes(server);
  constexpr double kMiB = 1 << 20;
  // The job must have grown the process for the check to mean anything.
  ASSERT_GT(peak - start_up, 64 * kMiB) << "peak " << peak / kMiB << " MiB";
  EXPECT_LT(idle - start_up, (peak - start_up) / 2)
      << "start-up " << start_up / kMiB << " MiB, peak " << peak / kMiB
      << " MiB, idle after the job " << idle / kMiB << " MiB";
  std::printf("resident: start-up %.0f MiB, job peak %.0f MiB, idle %.0f MiB\n",
              start_up / kMiB, peak / kMiB, idle / kMiB);
  RemoveTree(root);
}

}  // namespace
}  // namespace mg::testing
