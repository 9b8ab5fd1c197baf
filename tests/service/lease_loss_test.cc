// A replica that loses its lease while alive (every renewal fails, as with
// a store out of reach, or the renewal call never returns, as with a
// blocked connection) stops the run before the lease can pass to another
// replica, and leaves the job's files as they were: the next holder's run
// resumes from them (server/jobs/lease_keeper.h).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include "tests/service/harness.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

constexpr int kEndless = 1'000'000;
// Renewals every 4 s; the run stops once none succeeded for 8 s since the
// server started (at most ~8 s after the claim), and the lease expires 12 s
// after the claim, when the job is queued again and runs anew: the files are
// compared in between, from 1 s after the stop (a loaded machine's last
// step) for 1.5 s.
constexpr char kLeaseSeconds[] = "12";

// What a run writes (its attempt folders, server/util/job_paths.h), as a
// comparable value: each file's name, size and time.
std::string FilesOf(const std::string& job_dir) {
  std::string state;
  std::error_code ec;
  for (const auto& e :
       fs::recursive_directory_iterator(job_dir + "/attempts", ec)) {
    std::error_code stat_ec;
    state += e.path().string();
    if (e.is_regular_file(stat_ec)) {
      state +=
          " " + std::to_string(e.file_size(stat_ec)) + " " +
          std::to_string(e.last_write_time(stat_ec).time_since_epoch().count());
    }
    state += "\n";
  }
  return state;
}

bool LogShows(const ServerProcess& server, const std::string& text,
              double seconds) {
  const auto give_up = std::chrono::steady_clock::now() +
                       std::chrono::milliseconds(int(seconds * 1000));
  while (std::chrono::steady_clock::now() < give_up) {
    std::ifstream log(server.log_path());
    const std::string lines((std::istreambuf_iterator<char>(log)), {});
    if (lines.find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

void ExpectTheRunStopsAndLeavesItsFilesAlone(const char* renewal_fault) {
  const std::string root = MakeTempDir("mg-lease-loss-");
  WriteSyntheticCapture(root + "/capture", 3, 32);
  ScopedFault fault(renewal_fault);  // the server inherits it
  ServerProcess server(root + "/data",
                       {"--workers", "1", "--lease-seconds", kLeaseSeconds});
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  pb::Job job;
  ASSERT_TRUE(
      SubmitCapture(stub.get(), root + "/capture", PerPixel(kEndless, 32), &job)
          .ok());
  ASSERT_TRUE(WaitForState(stub.get(), job.id(), pb::RUNNING, 30));
  ASSERT_TRUE(LogShows(server, "lease lost: stopping the run", 20))
      << server.log_path();
  // The engine stops at its next step (milliseconds at 32^2).
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  const std::string job_dir = server.data_dir() + "/jobs/" + job.id();
  const std::string stopped = FilesOf(job_dir);
  // The mark is written after decoding; a run going on would checkpoint
  // every 10 steps (server/jobs/job_runner.cc).
  EXPECT_NE(stopped.find("progress"), std::string::npos)
      << "the run had started:\n"
      << stopped;
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  EXPECT_EQ(FilesOf(job_dir), stopped)
      << "a run without its lease went on writing";
  RemoveTree(root);
}

TEST(LeaseLoss, ARunWhoseRenewalsFailStopsAndLeavesItsFilesAlone) {
  ExpectTheRunStopsAndLeavesItsFilesAlone("renewal-fails");
}

// The renewal call blocks for good: only the watchdog's clock can stop the
// run, since no renewal ever returns to report the loss.
TEST(LeaseLoss, ARunWhoseRenewalHangsStopsAndLeavesItsFilesAlone) {
  ExpectTheRunStopsAndLeavesItsFilesAlone("renewal-hangs");
}

}  // namespace
}  // namespace mg::testing
