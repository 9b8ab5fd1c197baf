// What the deployment queries must exist in the real server's /metrics, and
// the endpoints the probes and the Docker health check use must answer.
// The server part runs once MG_BINARY_DIR/server/mgserver is built.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "tests/deploy/deploy_test_util.h"
#include "tests/deploy/http_get.h"

namespace mg::deploy_test {
namespace {

using nlohmann::json;

// One sample per label value the contract enumerates; a placeholder value for
// free-form labels. mg_job_loss has no series while no job runs.
std::string ExpositionFromContract(const std::string& skip_metric,
                                   const std::string& skip_label_value) {
  const json contract =
      json::parse(ReadFile(SourcePath("tests/deploy/contract.json")));
  const json values = {
      {"state", {"queued", "running", "succeeded", "failed", "cancelled"}},
      {"outcome", {"succeeded", "failed", "cancelled"}}};
  std::string text;
  for (const auto& [name, spec] : contract["metrics"].items()) {
    if (name == skip_metric) continue;
    const std::string type = spec["type"];
    text += "# HELP " + name + " test\n# TYPE " + name + " " + type + "\n";
    if (name == "mg_job_loss") continue;
    std::vector<std::string> label_sets = {""};
    for (const std::string label : spec["labels"]) {
      std::vector<std::string> extended;
      const json choices =
          values.contains(label) ? values[label] : json::array({"x"});
      for (const std::string& prefix : label_sets) {
        for (const std::string value : choices) {
          if (value == skip_label_value) continue;
          extended.push_back(prefix + (prefix.empty() ? "" : ",") + label +
                             "=\"" + value + "\"");
        }
      }
      label_sets = extended;
    }
    for (const std::string& labels : label_sets) {
      if (type == "histogram") {
        const std::string sep = labels.empty() ? "" : ",";
        text += name + "_bucket{" + labels + sep + "le=\"+Inf\"} 0\n";
        text += name + "_sum{" + labels + "} 0\n";
        text += name + "_count{" + labels + "} 0\n";
      } else {
        text += name + (labels.empty() ? "" : "{" + labels + "}") + " 0\n";
      }
    }
  }
  return text;
}

CommandResult CheckExposition(const std::string& text) {
  TempDir dir;
  const std::string file = dir.path() + "/metrics.txt";
  WriteFile(file, text);
  return Check("live", {file});
}

// The live check itself must tell a complete exposition from a short one.
TEST(LiveMetricsCheck, AcceptsTheContractsMetricsAtStartUp) {
  const CommandResult result = CheckExposition(ExpositionFromContract("", ""));
  EXPECT_EQ(result.exit_code, 0) << result.output;
}

TEST(LiveMetricsCheck, RejectsAMissingFamilyTheDashboardQueries) {
  const CommandResult result =
      CheckExposition(ExpositionFromContract("mg_queue_depth", ""));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_NE(result.output.find("panel 'Queue depth': mg_queue_depth"),
            std::string::npos)
      << result.output;
}

TEST(LiveMetricsCheck, RejectsAStateMissingAtStartUp) {
  const CommandResult result =
      CheckExposition(ExpositionFromContract("", "cancelled"));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_NE(result.output.find("lacks states ['cancelled']"), std::string::npos)
      << result.output;
}

// Runs mgserver on the given loopback ports with DIR/data as its data
// directory and its log in DIR/server.log; stops it with SIGTERM.
class Server {
 public:
  Server(const std::string& dir, int grpc_port, int metrics_port,
         const std::vector<std::string>& extra_args = {})
      : log_(dir + "/server.log") {
    const std::vector<std::string> fixed = {
        BinaryPath("server/mgserver"),
        "--listen",
        "127.0.0.1:" + std::to_string(grpc_port),
        "--metrics-listen",
        "127.0.0.1:" + std::to_string(metrics_port),
        "--data",
        dir + "/data",
        "--workers",
        "1",
        "--threads-per-worker",
        "1"};
    std::vector<std::string> args = fixed;
    args.insert(args.end(), extra_args.begin(), extra_args.end());
    std::vector<char*> argv;
    for (std::string& arg : args) argv.push_back(arg.data());
    argv.push_back(nullptr);
    pid_ = fork();
    if (pid_ == 0) {
      const int log = open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(log, STDOUT_FILENO);
      dup2(log, STDERR_FILENO);
      execv(argv[0], argv.data());
      _exit(127);
    }
  }
  ~Server() {
    if (pid_ <= 0 || exited_) return;
    kill(pid_, SIGTERM);
    for (int i = 0; i < 100 && !Exited(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    if (!Exited()) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  bool Exited() {
    if (!exited_ && pid_ > 0) exited_ = waitpid(pid_, nullptr, WNOHANG) == pid_;
    return exited_;
  }
  std::string Log() const { return ReadFile(log_); }

  // Polls /readyz until 200, the process exits, or 30 s pass; returns the
  // last status (0: no answer).
  int WaitUntilReady(int metrics_port) {
    HttpResponse ready;
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (std::chrono::steady_clock::now() < deadline && !Exited()) {
      ready = HttpGet(metrics_port, "/readyz");
      if (ready.status == 200) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    return ready.status;
  }

 private:
  std::string log_;
  pid_t pid_ = -1;
  bool exited_ = false;
};

// The ConfigMap, compose file and image may only use options the server has.
TEST(LiveMetrics, ServerAcceptsEveryOptionTheDeploymentUses) {
  ASSERT_TRUE(IsExecutable(BinaryPath("server/mgserver")))
      << "server/mgserver is missing";
  const CommandResult help =
      RunCommand({BinaryPath("server/mgserver"), "--help"});
  const json contract =
      json::parse(ReadFile(SourcePath("tests/deploy/contract.json")));
  for (const char* list : {"flags", "extra_flags"}) {
    for (const std::string flag : contract[list]) {
      EXPECT_NE(help.output.find("--" + flag), std::string::npos)
          << "mgserver --help lacks --" << flag << ":\n"
          << help.output;
    }
  }
}

// The image always passes --model /models; a fresh, empty model volume (the
// compose default) must still give a serving, per-pixel-only server.
TEST(LiveMetrics, ServerStartsWithTheImagesEmptyModelVolume) {
  ASSERT_TRUE(IsExecutable(BinaryPath("server/mgserver")))
      << "server/mgserver is missing";
  TempDir dir;
  const std::string models = dir.path() + "/models";
  ASSERT_EQ(RunCommand({"mkdir", models}).exit_code, 0);
  const int metrics_port = FreePort();
  Server server(dir.path(), FreePort(), metrics_port, {"--model", models});
  EXPECT_EQ(server.WaitUntilReady(metrics_port), 200) << server.Log();
}

TEST(LiveMetrics, ServerExposesEverythingTheDeploymentUses) {
  ASSERT_TRUE(IsExecutable(BinaryPath("server/mgserver")))
      << "server/mgserver is missing";
  TempDir dir;
  const int grpc_port = FreePort();
  const int metrics_port = FreePort();
  ASSERT_GT(grpc_port, 0);
  ASSERT_GT(metrics_port, 0);
  Server server(dir.path(), grpc_port, metrics_port);
  // The readiness probe: 200 once serving (the startup probe's budget is
  // minutes; a server without a model is ready in seconds).
  ASSERT_EQ(server.WaitUntilReady(metrics_port), 200) << server.Log();

  const HttpResponse healthz = HttpGet(metrics_port, "/healthz");
  EXPECT_EQ(healthz.status, 200);
  EXPECT_EQ(healthz.body.substr(0, 2), "ok");

  const HttpResponse metrics = HttpGet(metrics_port, "/metrics");
  ASSERT_EQ(metrics.status, 200);
  const std::string metrics_file = dir.path() + "/metrics.txt";
  WriteFile(metrics_file, metrics.body);
  const CommandResult live = Check("live", {metrics_file});
  EXPECT_EQ(live.exit_code, 0) << live.output;
  const CommandResult promtool =
      RunCommand({"promtool", "check", "metrics"}, metrics_file);
  EXPECT_EQ(promtool.exit_code, 0) << promtool.output;

  // The Docker HEALTHCHECK's command, against this server.
  ASSERT_TRUE(IsExecutable(BinaryPath("client/mgclient")))
      << "client/mgclient is missing";
  const CommandResult health =
      RunCommand({BinaryPath("client/mgclient"), "--server",
                  "127.0.0.1:" + std::to_string(grpc_port), "health"});
  EXPECT_EQ(health.exit_code, 0) << health.output;
}

}  // namespace
}  // namespace mg::deploy_test
