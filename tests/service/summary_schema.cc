#include "tests/service/summary_schema.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>

#include "materialgan/v1/materialgan.pb.h"
#include "tests/service/harness.h"
#include "tests/service/shell_command.h"

namespace mg::testing {

namespace fs = std::filesystem;
namespace gx = grpc::experimental;

namespace {

std::mutex recorded_mutex;
std::set<std::string>& Recorded() {
  static auto* recorded = new std::set<std::string>;
  return *recorded;
}

void Record(const pb::Job& job) {
  if (job.state() != pb::SUCCEEDED || job.summary_json().empty()) return;
  std::lock_guard<std::mutex> lock(recorded_mutex);
  Recorded().insert(job.summary_json());
}

// Reads the replies of the RPCs that carry summaries, by method.
class Recorder : public gx::Interceptor {
 public:
  explicit Recorder(std::string method) : method_(std::move(method)) {}
  void Intercept(gx::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            gx::InterceptionHookPoints::POST_RECV_MESSAGE)) {
      Inspect(methods->GetRecvMessage());
    }
    methods->Proceed();
  }

 private:
  void Inspect(const void* message) const {
    if (!message) return;  // the receive failed
    const std::string service = "/materialgan.v1.MaterialGan/";
    if (method_ == service + "GetJob" || method_ == service + "SubmitJob" ||
        method_ == service + "CancelJob") {
      Record(*static_cast<const pb::Job*>(message));
    } else if (method_ == service + "ListJobs") {
      for (const pb::Job& job :
           static_cast<const pb::ListJobsResponse*>(message)->jobs()) {
        Record(job);
      }
    } else if (method_ == service + "WatchJob") {
      const auto* event = static_cast<const pb::JobEvent*>(message);
      if (event->kind() != pb::SUMMARY) return;
      std::lock_guard<std::mutex> lock(recorded_mutex);
      Recorded().insert(event->summary_json());
    }
  }
  const std::string method_;
};

class RecorderFactory : public gx::ClientInterceptorFactoryInterface {
 public:
  gx::Interceptor* CreateClientInterceptor(gx::ClientRpcInfo* info) override {
    return new Recorder(info->method());
  }
};

// Validates every recorded summary once the process's tests are done: a
// failure here fails the test that ran (ctest runs one per process).
class ValidateRecorded : public ::testing::Environment {
 public:
  void TearDown() override {
    EXPECT_EQ(SummarySchemaViolations(RecordedSummaries()), "")
        << "summaries received by this test break "
           "proto/materialgan/v1/job_summary.schema.json";
  }
};

const ::testing::Environment* const kValidateRecorded =
    ::testing::AddGlobalTestEnvironment(new ValidateRecorded);

}  // namespace

std::string SummarySchemaViolations(const std::vector<std::string>& summaries) {
  if (summaries.empty()) return "";
  const std::string dir = MakeTempDir("mg-summaries-");
  const std::string documents = dir + "/summaries.jsonl";
  {
    std::ofstream out(documents);
    for (const std::string& s : summaries) out << s << '\n';
  }
  const ShellResult run =
      RunShell(std::string("/usr/bin/python3 ") + MG_SOURCE_DIR +
               "/tests/fixtures/validate_json.py " + MG_SOURCE_DIR +
               "/proto/materialgan/v1/job_summary.schema.json " + documents);
  fs::remove_all(dir);
  if (run.exit_code == 0) return "";
  return run.output.empty() ? "the schema validator did not run" : run.output;
}

std::unique_ptr<gx::ClientInterceptorFactoryInterface> SummaryRecorder() {
  return std::make_unique<RecorderFactory>();
}

std::vector<std::string> RecordedSummaries() {
  std::lock_guard<std::mutex> lock(recorded_mutex);
  return {Recorded().begin(), Recorded().end()};
}

}  // namespace mg::testing
