// mgclient's human-readable mode through a live server: a watched submit
// prints a result block (no raw JSON), list a table with the label, get the
// duration; progress stays off stderr when it is not a terminal.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "tests/service/harness.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

constexpr int kViews = 4, kSize = 32, kIterations = 7;

class ClientHuman : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = MakeTempDir("mg-human-");
    capture_ = root_ + "/capture";
    WriteSyntheticCapture(capture_, kViews, kSize);
    server_ = new ServerProcess(root_ + "/data");
    ASSERT_TRUE(server_->Start()) << "see " << server_->log_path();
  }
  static void TearDownTestSuite() {
    delete server_;
    RemoveTree(root_);
  }
  static std::vector<std::string> Args(std::vector<std::string> rest) {
    std::vector<std::string> a = {"--server", server_->address()};
    a.insert(a.end(), rest.begin(), rest.end());
    return a;
  }
  static inline std::string root_, capture_;
  static inline ServerProcess* server_ = nullptr;
};

// True when `line`, trimmed, parses as a JSON object.
bool IsJsonObjectLine(std::string line) {
  line.erase(0, line.find_first_not_of(" \t"));
  if (line.empty() || line.front() != '{') return false;
  return nlohmann::json::parse(line, nullptr, false).is_object();
}

TEST_F(ClientHuman, WatchedSubmitListAndGetReadAtAGlance) {
  const std::string label = "human-check";
  ClientResult r = RunClient(
      Args({"submit", capture_, "--method", "perpixel", "--iterations",
            std::to_string(kIterations), "--resolution", std::to_string(kSize),
            "--label", label, "--watch"}));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  std::istringstream out(r.out + "\n" + r.err);
  std::string line, id;
  bool mse_line = false, steps_line = false, files_line = false;
  while (std::getline(out, line)) {
    EXPECT_FALSE(IsJsonObjectLine(line)) << "raw JSON line: " << line;
    if (id.empty() && !line.empty()) id = line;  // submit prints the id first
    mse_line |=
        std::regex_search(line, std::regex(R"(final loss:\s+mse [0-9.e-]+)"));
    steps_line |= std::regex_search(
        line, std::regex("steps:\\s+" + std::to_string(kIterations) + "$"));
    files_line |= line.find("files:") != std::string::npos &&
                  line.find("dif.png") != std::string::npos;
  }
  EXPECT_TRUE(mse_line) << r.out;
  EXPECT_TRUE(steps_line) << r.out;  // the exact count asked for
  EXPECT_TRUE(files_line) << r.out;
  // Not a terminal: no carriage-return progress bar on stderr.
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << r.err;

  ClientResult list = RunClient(Args({"list"}));
  ASSERT_EQ(list.exit_code, 0) << list.err;
  std::istringstream rows(list.out);
  std::string header, row;
  ASSERT_TRUE(std::getline(rows, header));
  EXPECT_EQ(header.rfind("ID", 0), 0u) << list.out;
  for (const char* column : {"STATE", "METHOD", "LABEL", "CREATED", "DURATION"})
    EXPECT_NE(header.find(column), std::string::npos) << column;
  bool found = false;
  while (std::getline(rows, row)) {
    if (row.rfind(id, 0) != 0) continue;
    found = true;
    EXPECT_NE(row.find(label), std::string::npos) << row;
    EXPECT_NE(row.find("SUCCEEDED"), std::string::npos) << row;
    EXPECT_NE(row.find("perpixel"), std::string::npos) << row;
  }
  EXPECT_TRUE(found) << "job " << id << " not in\n" << list.out;

  ClientResult get = RunClient(Args({"get", id}));
  ASSERT_EQ(get.exit_code, 0) << get.err;
  EXPECT_TRUE(std::regex_search(
      get.out, std::regex(R"(duration:\s+([0-9]+\.[0-9] s|[0-9]+m [0-9]+s))")))
      << get.out;
  EXPECT_NE(get.out.find("result:"), std::string::npos) << get.out;
  EXPECT_NE(get.out.find("label:       " + label), std::string::npos);

  // --json stays one object per line.
  ClientResult json_list = RunClient(Args({"--json", "list"}));
  ASSERT_EQ(json_list.exit_code, 0);
  std::istringstream jl(json_list.out);
  while (std::getline(jl, line)) EXPECT_TRUE(IsJsonObjectLine(line)) << line;
}

TEST_F(ClientHuman, ListFiltersByStateAndLimit) {
  for (int seed : {11, 12}) {
    ClientResult r = RunClient(
        Args({"submit", capture_, "--method", "perpixel", "--iterations", "3",
              "--resolution", std::to_string(kSize), "--seed",
              std::to_string(seed), "--watch", "--quiet"}));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  ClientResult one = RunClient(Args({"list", "--limit", "1"}));
  ASSERT_EQ(one.exit_code, 0);
  EXPECT_EQ(std::count(one.out.begin(), one.out.end(), '\n'), 2) << one.out;
  ClientResult failed = RunClient(Args({"list", "--state", "failed"}));
  ASSERT_EQ(failed.exit_code, 0);
  EXPECT_EQ(failed.out, "");  // no failed jobs: no table
  EXPECT_NE(failed.err.find("no jobs"), std::string::npos);
}

}  // namespace
}  // namespace mg::testing
