// Folders no job needs leave DATA/jobs: at start-up and then every
// --orphan-sweep-seconds (server/jobs/orphan_sweep.h). ctest runs this suite
// on both stores (OnPostgres/, tests/CMakeLists.txt).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "tests/service/harness.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

// A folder of no job, last changed two hours ago: past any upload's commit.
void PlantOrphan(const fs::path& dir) {
  fs::create_directories(dir / "attempts" / "1");
  std::ofstream(dir / "attempts" / "1" / "checkpoint.pt") << "stale";
  fs::last_write_time(dir,
                      fs::file_time_type::clock::now() - std::chrono::hours(2));
}

bool GoneWithin(const fs::path& path, double seconds) {
  const auto give_up = std::chrono::steady_clock::now() +
                       std::chrono::milliseconds(int(seconds * 1000));
  while (fs::exists(path)) {
    if (std::chrono::steady_clock::now() > give_up) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return true;
}

TEST(OrphanSweep, FoldersNoJobNeedsGoAtStartUpAndThenPeriodically) {
  const std::string root = MakeTempDir("mg-orphans-");
  WriteSyntheticCapture(root + "/capture", 3, 32);
  const fs::path jobs = fs::path(root) / "data" / "jobs";
  PlantOrphan(jobs / "deleted-while-running");
  ServerProcess server(root + "/data", {"--orphan-sweep-seconds", "1"});
  ASSERT_TRUE(server.Start()) << server.log_path();
  EXPECT_FALSE(fs::exists(jobs / "deleted-while-running"))
      << "not swept at start-up";

  auto stub = server.Stub();
  pb::Job job;
  ASSERT_TRUE(
      SubmitCapture(stub.get(), root + "/capture", PerPixel(5, 32), &job).ok());
  ASSERT_TRUE(WaitForState(stub.get(), job.id(), pb::SUCCEEDED, 60));
  const fs::path done = jobs / job.id();
  ASSERT_TRUE(fs::exists(done / "output" / "dif.png"));
  // Removed once SUCCEEDED committed, which GetJob may see a moment before.
  EXPECT_TRUE(GoneWithin(done / "attempts", 5)) << "an ended job kept them";

  // A stale run wrote into its folder after the job ended; another left a
  // folder of a job deleted since.
  fs::create_directories(done / "attempts" / "1");
  std::ofstream(done / "attempts" / "1" / "checkpoint.pt") << "late";
  PlantOrphan(jobs / "ghost");
  EXPECT_TRUE(GoneWithin(done / "attempts", 10)) << server.log_path();
  EXPECT_TRUE(GoneWithin(jobs / "ghost", 10)) << server.log_path();
  EXPECT_TRUE(fs::exists(done / "output" / "dif.png"));
  EXPECT_TRUE(fs::exists(done / "input"));
  RemoveTree(root);
}

}  // namespace
}  // namespace mg::testing
