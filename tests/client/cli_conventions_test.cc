// mgclient's command-line conventions against a live mgserver: --token-file,
// one line or one JSON object per error, submit's flags as mgrecon spells
// them (old spellings still work and say so), list --label, delete's line.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tests/service/harness.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr char kToken[] = "carol-token";

class CliConventions : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = MakeTempDir("mg-cli-");
    capture_ = root_ + "/capture";
    token_file_ = root_ + "/token";
    WriteSyntheticCapture(capture_, 4, 32);
    std::ofstream(root_ + "/tokens") << kToken << " carol\n";
    std::ofstream(token_file_) << kToken << "\n";
    server_ =
        new ServerProcess(root_ + "/data", {"--tokens", root_ + "/tokens"});
    ASSERT_TRUE(server_->Start()) << "see " << server_->log_path();
  }
  static void TearDownTestSuite() {
    delete server_;
    RemoveTree(root_);
  }
  // mgclient with the server and the token file.
  static ClientResult Client(std::vector<std::string> rest) {
    std::vector<std::string> a = {"--server", server_->address(),
                                  "--token-file", token_file_};
    a.insert(a.end(), rest.begin(), rest.end());
    return RunClient(a);
  }
  // A finished per-pixel job of a few 16^2 steps with `flags`; the reply's
  // job object.
  static json Submit(std::vector<std::string> flags, ClientResult* r) {
    std::vector<std::string> a = {"--json",   "submit",   capture_,
                                  "--method", "perpixel", "--iterations",
                                  "2",        "--watch",  "--quiet"};
    a.insert(a.end(), flags.begin(), flags.end());
    *r = Client(a);
    std::istringstream lines(r->out);
    std::string first;
    std::getline(lines, first);
    return json::parse(first, nullptr, false);
  }
  static inline std::string root_, capture_, token_file_;
  static inline ServerProcess* server_ = nullptr;
};

// The one JSON line of `out`, parsed (null when it is not exactly one).
json OnlyJsonLine(const std::string& out) {
  if (std::count(out.begin(), out.end(), '\n') != 1) return nullptr;
  return json::parse(out, nullptr, false);
}

TEST_F(CliConventions, TokenFileAuthenticates) {
  ClientResult ok = Client({"list"});
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  ClientResult none = RunClient({"--server", server_->address(), "list"});
  EXPECT_EQ(none.exit_code, 5) << none.err;  // not authenticated
  ClientResult both = Client({"--token", kToken, "list"});
  EXPECT_EQ(both.exit_code, 2) << "--token and --token-file exclude each other";
  ClientResult missing = RunClient({"--server", server_->address(),
                                    "--token-file", root_ + "/absent", "list"});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find(root_ + "/absent"), std::string::npos)
      << missing.err;
}

TEST_F(CliConventions, EveryErrorIsOneLineOrOneJsonObject) {
  // A well-formed id (server/jobs/job_id.h) that names no job.
  const std::string absent(32, 'a');
  ClientResult human = Client({"get", absent});
  EXPECT_EQ(human.exit_code, 6);
  EXPECT_EQ(human.out, "");
  EXPECT_EQ(std::count(human.err.begin(), human.err.end(), '\n'), 1)
      << human.err;
  EXPECT_EQ(human.err.rfind("mgclient: get " + absent + ": ", 0), 0u)
      << human.err;

  ClientResult machine = Client({"--json", "get", absent});
  EXPECT_EQ(machine.exit_code, 6);
  const json e = OnlyJsonLine(machine.out);
  ASSERT_TRUE(e.is_object()) << machine.out;
  EXPECT_EQ(e["error"]["code"], "NOT_FOUND");
  EXPECT_EQ(e["error"]["reason"], "NOT_FOUND");  // the server's ErrorInfo
  EXPECT_NE(e["error"]["message"].get<std::string>().find(absent),
            std::string::npos);

  ClientResult anonymous =
      RunClient({"--server", server_->address(), "--json", "list"});
  EXPECT_EQ(OnlyJsonLine(anonymous.out)["error"]["code"], "UNAUTHENTICATED")
      << anonymous.out;
  ClientResult usage = Client({"--json", "submit"});  // no capture given
  EXPECT_EQ(usage.exit_code, 2);
  EXPECT_EQ(OnlyJsonLine(usage.out)["error"]["code"], "INVALID_ARGUMENT")
      << usage.out;
  ClientResult local = Client({"--json", "submit", root_ + "/absent"});
  EXPECT_EQ(local.exit_code, 2);
  EXPECT_EQ(OnlyJsonLine(local.out)["error"]["reason"], "") << local.out;
}

TEST_F(CliConventions, SubmitListAndDelete) {
  ClientResult r;
  const json a = Submit({"--working-resolution", "16", "--refine", "0",
                         "--turntable-frames", "2", "--label", "conv-a"},
                        &r);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("deprecated"), std::string::npos) << r.err;
  EXPECT_EQ(a["options"]["working_resolution"], 16);
  EXPECT_EQ(a["options"]["refine_resolutions"], json::array({0}));
  EXPECT_EQ(a["options"]["turntable_frames"], 2);

  // The old spellings: --resolution and a space-separated --refine.
  const json b = Submit({"--resolution", "16", "--refine", "16", "32",
                         "--refine-iterations", "1", "--label", "conv-b"},
                        &r);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("--resolution is deprecated"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("--refine with spaces is deprecated"), std::string::npos)
      << r.err;
  EXPECT_EQ(b["options"]["working_resolution"], 16);
  EXPECT_EQ(b["options"]["refine_resolutions"], json::array({16, 32}));

  ClientResult listed = Client({"--json", "list", "--label", "conv-a"});
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  const json only = OnlyJsonLine(listed.out);
  ASSERT_TRUE(only.is_object()) << listed.out;
  EXPECT_EQ(only["id"], a["id"]);

  const std::string id_a = a["id"], id_b = b["id"];
  ClientResult deleted = Client({"delete", id_a});
  EXPECT_EQ(deleted.exit_code, 0) << deleted.err;
  EXPECT_EQ(deleted.out, "deleted " + id_a + "\n");
  ClientResult deleted_json = Client({"--json", "delete", id_b});
  EXPECT_EQ(deleted_json.exit_code, 0) << deleted_json.err;
  EXPECT_EQ(OnlyJsonLine(deleted_json.out),
            json({{"id", id_b}, {"deleted", true}}));
  EXPECT_EQ(Client({"get", id_a}).exit_code, 6);
}

}  // namespace
}  // namespace mg::testing
