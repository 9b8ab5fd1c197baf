// `mgclient submit --watch` in a real pseudo-terminal (tmux) of 80 and 200
// columns against a live mgserver: no line wraps (tmux joins wrapped rows
// back with capture-pane -J, so a wrapped line shows longer than the pane),
// the bar uses the width it has, and the result block arrives whole.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <sstream>
#include <thread>

#include "client/display_width.h"
#include "tests/packaging/run.h"
#include "tests/service/harness.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

constexpr char kExitMarker[] = "mgclient-exit=";
constexpr double kJobSeconds = 120;

class PseudoTerminal : public ::testing::TestWithParam<int> {
 protected:
  static void SetUpTestSuite() {
    client::UseUtf8CharacterWidths();
    root_ = MakeTempDir("mg-pty-");
    server_ = new ServerProcess(root_ + "/data");
    ASSERT_TRUE(server_->Start()) << "see " << server_->log_path();
  }
  static void TearDownTestSuite() {
    delete server_;
    RemoveTree(root_);
  }
  static inline std::string root_;
  static inline ServerProcess* server_ = nullptr;
};

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    line.erase(line.find_last_not_of(' ') + 1);
    lines.push_back(line);
  }
  return lines;
}

TEST_P(PseudoTerminal, WatchFitsTheWidthAndKeepsTheResultWhole) {
  const int columns = GetParam();
  const std::string socket = root_ + "/tmux-" + std::to_string(columns);
  const std::string tmux = "tmux -S " + Quoted(socket) + " -f /dev/null ";
  const std::string command =
      Quoted(std::string(MG_BINARY_DIR) + "/client/mgclient") + " --server " +
      server_->address() + " submit " +
      Quoted(std::string(MG_SOURCE_DIR) + "/samples/cards-blue") +
      " --method perpixel --iterations 60 --working-resolution 64"
      " --refine 0 --seed " +
      std::to_string(columns) +  // not the cache's
      " --watch; echo " + kExitMarker + "$?; sleep 600";
  RunResult started =
      RunCommand(tmux + "new-session -d -s watch -x " +
                 std::to_string(columns) + " -y 60 " + Quoted(command));
  ASSERT_EQ(started.exit_code, 0) << started.output;

  std::string pane;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration<double>(kJobSeconds);
  while (pane.find(kExitMarker) == std::string::npos &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    pane = RunCommand(tmux + "capture-pane -p -J -S - -t watch").output;
  }
  RunCommand(tmux + "kill-server");
  ASSERT_NE(pane.find(std::string(kExitMarker) + "0"), std::string::npos)
      << pane;

  size_t bar_columns = 0;  // the last step's bar, left on its row
  bool succeeded = false;
  const std::vector<std::string> lines = Lines(pane);
  for (const std::string& line : lines) {
    EXPECT_LE(client::DisplayWidth(line), static_cast<size_t>(columns))
        << "wrapped at " << columns << " columns: " << line;
    if (line.rfind("[#", 0) == 0 && line.find("60/60") != std::string::npos)
      bar_columns = client::DisplayWidth(line);
    succeeded |= line.find("SUCCEEDED") != std::string::npos;
  }
  EXPECT_TRUE(succeeded) << pane;
  EXPECT_GT(bar_columns, 0u) << pane;
  // With room the bar and all its parts take more than 80 columns.
  if (columns > 80) {
    EXPECT_GT(bar_columns, 80u) << pane;
  }

  // The result block: "result:", then indented "key: value" lines, each
  // value on its own line (a wrapped value continues indented).
  auto result = std::find(lines.begin(), lines.end(), "result:");
  ASSERT_NE(result, lines.end()) << pane;
  std::string block;
  for (auto it = result + 1; it != lines.end() && it->rfind("  ", 0) == 0; ++it)
    block += *it + "\n";
  for (const char* key :
       {"  method:", "  steps:", "  final loss:", "  time:", "  files:"})
    EXPECT_NE(block.find(key), std::string::npos) << key << " in\n" << pane;
  EXPECT_NE(block.find("steps:      60"), std::string::npos) << block;
  EXPECT_NE(block.find("dif.png"), std::string::npos) << block;
}

INSTANTIATE_TEST_SUITE_P(Columns, PseudoTerminal, ::testing::Values(80, 200));

}  // namespace
}  // namespace mg::testing
