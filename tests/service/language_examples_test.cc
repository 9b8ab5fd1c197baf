// The Python, Node and Go clients of examples/ against a fresh mgserver, run
// exactly as docs/api.md shows them: each submits a per-pixel job with a
// token, breaks its watch stream on purpose and resumes it, and downloads
// maps that decode at the photos' size; a wrong token ends it with
// mgclient's exit code for UNAUTHENTICATED.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <regex>

#include "tests/service/harness.h"
#include "tests/service/job_results.h"
#include "tests/service/shell_command.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

constexpr int kViews = 3, kSize = 32, kIterations = 5;
// Small enough that every watch breaks at least once before the job ends.
constexpr int kBreakStreamAfter = 3;
constexpr char kToken[] = "integrator-token";
constexpr int kExitAuth = 5;  // client/exit_codes.h

struct Example {
  const char* name;
  std::string command;  // run in the source tree
  int seed;             // of its capture: no job is another's cache hit
  // `go run` reports the program's status as "exit status N" and exits 1.
  int auth_exit;
};

const Example kExamples[] = {
    {"Python", "/usr/bin/python3 examples/python/submit.py", 1, kExitAuth},
    {"Node", "node examples/node/submit.js", 2, kExitAuth},
    {"Go", "go run ./examples/go", 3, 1},
};

ShellResult RunExample(const Example& example, const std::string& args) {
  return RunShell("cd '" + std::string(MG_SOURCE_DIR) + "' && " +
                  example.command + " " + args);
}

class LanguageExamples : public ::testing::TestWithParam<Example> {
 protected:
  static void SetUpTestSuite() {
    root_ = MakeTempDir("mg-examples-");
    std::ofstream(root_ + "/tokens") << kToken << " integrator\n";
    server_ =
        new ServerProcess(root_ + "/data", {"--tokens", root_ + "/tokens"});
    ASSERT_TRUE(server_->Start()) << "see " << server_->log_path();
  }
  static void TearDownTestSuite() {
    delete server_;
    RemoveTree(root_);
  }
  // A capture of its own for each example.
  std::string Args(const std::string& token, const std::string& out) const {
    const std::string capture = root_ + "/capture-" + GetParam().name;
    if (!fs::exists(capture)) {
      WriteSyntheticCapture(capture, kViews, kSize, GetParam().seed);
    }
    return "--server " + server_->address() + " --token " + token + " " +
           capture + " " + out;
  }
  static inline std::string root_;
  static inline ServerProcess* server_ = nullptr;
};

TEST_P(LanguageExamples, SubmitsResumesItsWatchAndDownloadsTheMaps) {
  const std::string out = root_ + "/out-" + GetParam().name;
  const ShellResult run = RunExample(
      GetParam(), Args(kToken, out) + " --iterations " +
                      std::to_string(kIterations) + " --resolution " +
                      std::to_string(kSize) + " --break-stream-after " +
                      std::to_string(kBreakStreamAfter));
  ASSERT_EQ(run.exit_code, 0) << run.output;

  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      run.output, m,
      std::regex(R"(job (\S+) SUCCEEDED: events to seq (\d+), (\d+) resumed)")))
      << run.output;
  // The resumed watches reached the stream's last event.
  auto stub = server_->Stub();
  const auto events = WatchAll(stub.get(), m[1], nullptr, kToken);
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(std::stoll(m[2]), events.back().seq()) << run.output;
  EXPECT_GE(std::stoi(m[3]), 1) << run.output;

  for (const char* map : {"dif.png", "nom.png", "rgh.png", "spe.png"}) {
    const cv::Mat image = cv::imread(out + "/" + map, cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(image.empty()) << map << " missing or not a PNG\n"
                                << run.output;
    EXPECT_EQ(image.cols, kSize) << map;
    EXPECT_EQ(image.rows, kSize) << map;
  }
}

TEST_P(LanguageExamples, AWrongTokenEndsWithTheAuthExitCode) {
  const ShellResult run =
      RunExample(GetParam(), Args("wrong-token", root_ + "/refused"));
  EXPECT_EQ(run.exit_code, GetParam().auth_exit) << run.output;
  EXPECT_NE(run.output.find("UNAUTHENTICATED"), std::string::npos)
      << run.output;
  if (GetParam().auth_exit != kExitAuth) {
    EXPECT_NE(run.output.find("exit status " + std::to_string(kExitAuth)),
              std::string::npos)
        << run.output;
  }
}

INSTANTIATE_TEST_SUITE_P(Examples, LanguageExamples,
                         ::testing::ValuesIn(kExamples),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace mg::testing
