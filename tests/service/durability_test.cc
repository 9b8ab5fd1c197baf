// An accepted job is on disk before the reply says so, and its results
// before it is SUCCEEDED: mgserver runs under tests/fixtures/fsync_log.cc,
// which records every path it fsyncs.
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "tests/service/harness.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

// "DEV:INODE" of every descriptor the server synced.
std::set<std::string> SyncedInodes(const std::string& log) {
  std::set<std::string> inodes;
  std::ifstream in(log);
  for (std::string line; std::getline(in, line);)
    inodes.insert(line.substr(0, line.find(' ')));
  return inodes;
}

std::string Inode(const fs::path& path) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0) return "missing " + path.string();
  return std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
}

// Every file and folder under `dir`, and `dir` itself.
std::vector<fs::path> Tree(const fs::path& dir) {
  std::vector<fs::path> all = {dir};
  for (const auto& e : fs::recursive_directory_iterator(dir))
    all.push_back(e.path());
  return all;
}

TEST(Durability, AcceptedUploadsAndResultsAreSyncedToDisk) {
  const std::string root = MakeTempDir("mg-durable-");
  WriteSyntheticCapture(root + "/capture", 3, 32);
  const std::string log = root + "/fsync.log";
  setenv("LD_PRELOAD", MG_FSYNC_LOG_LIB, 1);
  setenv("MG_FSYNC_LOG", log.c_str(), 1);
  ServerProcess server(root + "/data", {"--workers", "1"});
  const bool started = server.Start();
  unsetenv("LD_PRELOAD");
  unsetenv("MG_FSYNC_LOG");
  ASSERT_TRUE(started) << server.log_path();
  auto stub = server.Stub();
  pb::Job job;
  ASSERT_TRUE(
      SubmitCapture(stub.get(), root + "/capture", PerPixel(2, 32), &job).ok());

  // Read at once: what the reply promised must already be on disk, every
  // input file and every directory entry down to it.
  const fs::path jobs = fs::path(root) / "data" / "jobs";
  const fs::path dir = jobs / job.id();
  std::set<std::string> synced = SyncedInodes(log);
  std::vector<fs::path> accepted = Tree(dir / "input");
  accepted.push_back(dir);
  accepted.push_back(jobs);
  for (const auto& p : accepted)
    EXPECT_TRUE(synced.count(Inode(p)))
        << p << " was not fsynced before the job was accepted";

  ASSERT_TRUE(WaitForState(stub.get(), job.id(), pb::SUCCEEDED, 60));
  synced = SyncedInodes(log);
  ASSERT_TRUE(fs::exists(dir / "output" / "maps.f32"));
  for (const auto& p : Tree(dir / "output"))
    EXPECT_TRUE(synced.count(Inode(p)))
        << p << " was not fsynced before the job SUCCEEDED";
  EXPECT_TRUE(synced.count(Inode(dir)));
  RemoveTree(root);
}

}  // namespace
}  // namespace mg::testing
