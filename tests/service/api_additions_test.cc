// The integrator-facing API additions of issue 14 against a real mgserver:
// GetServerInfo (and `mgclient info --json`), WatchJob resuming after a
// sequence number, ListJobs' view and filters, Job.updated_unix_ms, the live
// /metrics scrape (RPC latency histogram, process_* metrics), JSON log
// fields, and mgclient's retry of a call that met a server not yet up.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <thread>

#include "tests/service/harness.h"
#include "tests/service/job_results.h"
#include "tests/service/reason_matcher.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kMaxImages = 9;

class ApiAdditions : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = MakeTempDir("mg-api-");
    WriteSyntheticCapture(root_ + "/capture", 3, 32);
    server_ = new ServerProcess(
        root_ + "/data",
        {"--workers", "1", "--log-json", "--max-images",
         std::to_string(kMaxImages), "--max-upload-bytes", "3000000"});
    ASSERT_TRUE(server_->Start()) << server_->log_path();
  }
  static void TearDownTestSuite() {
    delete server_;
    RemoveTree(root_);
  }
  // Submits the capture as a per-pixel job and waits for it to succeed.
  static pb::Job RunJob(const std::string& label) {
    auto stub = server_->Stub();
    pb::SubmitHeader header;
    *header.mutable_options() = PerPixel(3, 32);
    header.set_label(label);
    pb::Job job;
    grpc::Status s =
        SubmitFiles(stub.get(), header, ReadFolder(root_ + "/capture"), &job);
    EXPECT_TRUE(s.ok()) << s.error_message();
    pb::Job last;
    EXPECT_TRUE(WaitForState(stub.get(), job.id(), pb::SUCCEEDED, 60, &last))
        << last.error();
    return last;
  }
  static std::vector<pb::Job> List(const pb::ListJobsRequest& request) {
    auto stub = server_->Stub();
    auto ctx = Context();
    pb::ListJobsResponse reply;
    grpc::Status s = stub->ListJobs(ctx.get(), request, &reply);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return {reply.jobs().begin(), reply.jobs().end()};
  }
  static std::string Scrape() {
    httplib::Client http("127.0.0.1", server_->metrics_port());
    auto res = http.Get("/metrics");
    return res && res->status == 200 ? res->body : "";
  }
  static inline std::string root_;
  static inline ServerProcess* server_ = nullptr;
};

TEST_F(ApiAdditions, ServerInfoReportsTheConfiguredLimits) {
  auto stub = server_->Stub();
  auto ctx = Context();
  pb::ServerInfo info;
  grpc::Status s =
      stub->GetServerInfo(ctx.get(), pb::GetServerInfoRequest(), &info);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_FALSE(info.version().empty());
  EXPECT_EQ(info.limits().max_images(), kMaxImages);
  EXPECT_EQ(info.limits().max_upload_bytes(), 3000000);
  EXPECT_EQ(info.limits().max_holdout(), kMaxImages - 1);
  EXPECT_GT(info.limits().max_pixels(), 0);
  EXPECT_GT(info.limits().max_label_bytes(), 0);
  EXPECT_GT(info.limits().max_iterations(), 0);
  // No model: per-pixel only, and no model files or hash.
  ASSERT_EQ(info.methods_size(), 1);
  EXPECT_EQ(info.methods(0), pb::PERPIXEL);
  EXPECT_TRUE(info.model_files().empty());
  EXPECT_TRUE(info.model_hash().empty());
  EXPECT_EQ(info.store(), "sqlite");
  EXPECT_EQ(info.device(), "cpu");
  const std::set<int> resolutions(info.limits().resolutions().begin(),
                                  info.limits().resolutions().end());
  EXPECT_TRUE(resolutions.count(256) && resolutions.count(8));
  EXPECT_FALSE(resolutions.count(300));

  // The same answer, as mgclient prints it for scripts.
  ClientResult r =
      RunClient({"--server", server_->address(), "--json", "info"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json printed = json::parse(r.out);
  EXPECT_EQ(printed.at("version"), info.version());
  EXPECT_EQ(printed.at("limits").at("max_images"), kMaxImages);
  EXPECT_EQ(printed.at("limits").at("max_upload_bytes"), "3000000");
  EXPECT_EQ(printed.at("methods"), json::array({"PERPIXEL"}));
  EXPECT_EQ(printed.at("device"), "cpu");
  ClientResult human = RunClient({"--server", server_->address(), "info"});
  ASSERT_EQ(human.exit_code, 0) << human.err;
  EXPECT_NE(human.out.find("images per job: 9"), std::string::npos)
      << human.out;
}

TEST_F(ApiAdditions, WatchResumesAfterASequenceNumberWithoutDuplicates) {
  const pb::Job job = RunJob("resume");
  auto stub = server_->Stub();
  const std::vector<pb::JobEvent> all = WatchAll(stub.get(), job.id());
  ASSERT_GE(all.size(), 3u);
  // A finished job's history may skip PROGRESS events, never reorder.
  for (size_t i = 1; i < all.size(); ++i) {
    EXPECT_GT(all[i].seq(), all[i - 1].seq());
  }
  const int64_t seen = all[all.size() / 2 - 1].seq();
  auto ctx = Context();
  pb::WatchJobRequest request;
  request.set_id(job.id());
  request.set_after_seq(seen);
  auto reader = stub->WatchJob(ctx.get(), request);
  std::vector<int64_t> rest;
  pb::JobState last = pb::JOB_STATE_UNSPECIFIED;
  for (pb::JobEvent e; reader->Read(&e);) {
    rest.push_back(e.seq());
    last = e.state();
  }
  ASSERT_TRUE(reader->Finish().ok());
  std::vector<int64_t> expected;
  for (const pb::JobEvent& e : all) {
    if (e.seq() > seen) expected.push_back(e.seq());
  }
  EXPECT_EQ(rest, expected);  // exactly the unseen ones, each once
  EXPECT_EQ(last, pb::SUCCEEDED);

  // Past the end: only the terminal state, never an empty stream.
  auto late_ctx = Context();
  request.set_after_seq(all.back().seq() + 100);
  auto late = stub->WatchJob(late_ctx.get(), request);
  std::vector<pb::JobEvent> tail;
  for (pb::JobEvent e; late->Read(&e);) tail.push_back(e);
  ASSERT_TRUE(late->Finish().ok());
  ASSERT_EQ(tail.size(), 1u);
  EXPECT_EQ(tail[0].state(), pb::SUCCEEDED);
}

TEST_F(ApiAdditions, ListFiltersByLabelAndUpdateTimeAndLeavesSummaryOut) {
  const pb::Job first = RunJob("filter-a");
  ASSERT_GT(first.updated_unix_ms(), 0);
  EXPECT_GE(first.updated_unix_ms(), first.finished_unix_ms());
  const pb::Job second = RunJob("filter-b");

  pb::ListJobsRequest by_label;
  by_label.set_label_filter("filter-a");
  std::vector<pb::Job> a = List(by_label);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].id(), first.id());
  EXPECT_FALSE(a[0].summary_json().empty());  // FULL by default

  pb::ListJobsRequest recent;
  recent.set_updated_after_unix_ms(first.updated_unix_ms());
  std::vector<pb::Job> newer = List(recent);
  ASSERT_EQ(newer.size(), 1u);
  EXPECT_EQ(newer[0].id(), second.id());

  pb::ListJobsRequest basic;
  basic.set_view(pb::JOB_VIEW_BASIC);
  basic.set_label_filter("filter-b");
  std::vector<pb::Job> b = List(basic);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_TRUE(b[0].summary_json().empty());
  EXPECT_EQ(b[0].state(), pb::SUCCEEDED);
}

TEST_F(ApiAdditions, LiveScrapeHasRpcLatencyAndProcessMetrics) {
  RunJob("scrape");
  auto stub = server_->Stub();
  auto ctx = Context();
  pb::GetJobRequest missing;
  missing.set_id("0000000000000000");
  pb::Job ignored;
  EXPECT_THAT(stub->GetJob(ctx.get(), missing, &ignored),
              IsRefusal(grpc::StatusCode::NOT_FOUND, "NOT_FOUND"));
  const std::string text = Scrape();
  ASSERT_FALSE(text.empty());
  for (const char* sample :
       {"grpc_server_handled_total{grpc_code=\"NotFound\","
        "grpc_method=\"GetJob\",grpc_service=\"materialgan.v1.MaterialGan\","
        "grpc_type=\"unary\"} 1",
        "grpc_server_handling_seconds_count{grpc_method=\"SubmitJob\","
        "grpc_service=\"materialgan.v1.MaterialGan\",grpc_type=\"client_"
        "stream\"} ",
        "mg_grpc_requests_total{code=\"NOT_FOUND\",method=\"GetJob\"} 1",
        "mg_queue_wait_seconds_count{method=\"perpixel\"} ",
        "mg_job_run_seconds_count{method=\"perpixel\"} ",
        "mg_uploads_in_flight 0", "mg_upload_staging_bytes 0",
        "mg_worker_busy_seconds_total ", "process_cpu_seconds_total ",
        "process_virtual_memory_bytes ", "process_max_fds ",
        "process_start_time_seconds ", "mg_build_info{model_hash=\"none\","}) {
    EXPECT_NE(text.find(sample), std::string::npos) << sample << "\n" << text;
  }
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      text, m, std::regex("\nprocess_resident_memory_bytes ([0-9.e+]+)\n")));
  EXPECT_GT(std::stod(m[1]), 1e6);
  ASSERT_TRUE(
      std::regex_search(text, m, std::regex("\nprocess_open_fds ([0-9]+)\n")));
  EXPECT_GT(std::stoi(m[1]), 3);  // stdio + listeners + the job store
  ASSERT_TRUE(std::regex_search(
      text, m, std::regex("\nmg_worker_busy_seconds_total ([0-9.e+-]+)\n")));
  EXPECT_GT(std::stod(m[1]), 0);

  const std::string file = root_ + "/scrape.txt";
  std::ofstream(file) << text;
  const std::string cmd =
      "promtool check metrics < " + file + " > " + root_ + "/promtool.log 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
}

// --log-json: every line one valid JSON object, context in fields.
TEST_F(ApiAdditions, JsonLogCarriesContextFieldsAndStaysValidUtf8) {
  const pb::Job job = RunJob("log");
  auto stub = server_->Stub();
  // A refused call whose text carries control bytes, a quote and a
  // multibyte character. (Invalid UTF-8 cannot travel in a proto3 string:
  // gRPC refuses the request before the handler; json_escape_test covers
  // the escaping of invalid bytes.)
  auto ctx = Context();
  pb::GetJobRequest bad;
  bad.set_id("x\x01\n\"\xc3\xa9");
  pb::Job ignored;
  EXPECT_FALSE(stub->GetJob(ctx.get(), bad, &ignored).ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(200));

  std::ifstream log(server_->log_path());
  bool job_line = false, refused_line = false;
  int lines = 0;
  for (std::string line; std::getline(log, line);) {
    if (line.rfind("{", 0) != 0) continue;  // gRPC's own stderr lines
    ++lines;
    json entry;  // nlohmann::json refuses invalid UTF-8
    ASSERT_NO_THROW(entry = json::parse(line)) << line;
    const std::string msg = entry.at("msg");
    if (entry.value("job_id", "") == job.id()) {
      job_line = true;
      EXPECT_EQ(msg.find(job.id()), std::string::npos) << line;
    }
    if (entry.value("rpc", "") == "GetJob" && entry.contains("code")) {
      refused_line = true;
      EXPECT_NE(entry.at("code"), "OK") << line;
    }
  }
  EXPECT_GT(lines, 3);
  EXPECT_TRUE(job_line) << "no line with job_id " << job.id();
  EXPECT_TRUE(refused_line) << "no GetJob NOT_FOUND line";
}

// mgclient info against a port whose server starts a second later: gRPC's
// retry policy turns the first UNAVAILABLE answers into a success.
TEST(ClientRetry, InfoWaitsForAServerThatIsStarting) {
  const std::string dir = MakeTempDir("mg-retry-");
  const int port = FreePort();
  const std::string address = "127.0.0.1:" + std::to_string(port);
  pid_t server = -1;
  std::thread starter([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(1200));
    server = fork();
    if (server == 0) {
      const int log = open((dir + "/server.log").c_str(),
                           O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(log, STDOUT_FILENO);
      dup2(log, STDERR_FILENO);
      const std::string binary =
          std::string(MG_BINARY_DIR) + "/server/mgserver";
      execl(binary.c_str(), binary.c_str(), "--listen", address.c_str(),
            "--data", (dir + "/data").c_str(), "--metrics-listen", "off",
            "--threads-per-worker", "1", nullptr);
      _exit(127);
    }
  });
  const auto t0 = std::chrono::steady_clock::now();
  ClientResult r =
      RunClient({"--server", address, "--timeout", "20", "--json", "info"});
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  starter.join();
  if (server > 0) {
    kill(server, SIGKILL);
    waitpid(server, nullptr, 0);
  }
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_GT(waited, 1.0);  // it did meet the missing server first
  EXPECT_NE(r.out.find("\"version\""), std::string::npos) << r.out;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mg::testing
