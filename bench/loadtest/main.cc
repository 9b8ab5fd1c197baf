// mgloadtest: N clients each submit a capture, watch the job to its end and
// repeat, for a bounded time against one mgserver. Reports throughput,
// latency percentiles (accept and end to end) and errors by status code.
// --ids-file lists every accepted job, so that a soak that kills the server
// meanwhile (scripts/soak) can check each one afterwards.
#include <grpcpp/grpcpp.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include "client/upload.h"
#include "generated/version.h"
#include "materialgan/v1/materialgan.grpc.pb.h"

namespace {

namespace fs = std::filesystem;
namespace pb = ::materialgan::v1;
using Clock = std::chrono::steady_clock;

// One attempt's deadline; a job's watch gives up after kWatchTimeout.
constexpr std::chrono::seconds kCallTimeout{30};
constexpr std::chrono::seconds kWatchTimeout{600};
// A submission begun before --duration ends is retried this much longer.
constexpr std::chrono::seconds kSubmitGrace{60};

struct Config {
  std::string server = "127.0.0.1:50051", token, capture, ids_file;
  int clients = 4;
  double duration_s = 30;
  std::string method = "perpixel";
  int iterations = 20, resolution = 0;
  bool allow_cache = false, json = false, no_refine = false;
};

struct Stats {
  std::mutex mu;
  std::vector<double> accept_s, total_s;
  std::map<std::string, int> errors;   // status code or final state
  std::map<std::string, int> retries;  // transient failures survived
  int succeeded = 0;
  std::ofstream ids;  // accepted job ids, one a line, when asked
};

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  size_t i = static_cast<size_t>(p / 100.0 * (v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

std::map<std::string, std::string> ReadCapture(const std::string& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::ifstream in(e.path(), std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    files[e.path().filename().string()] = s.str();
  }
  return files;
}

std::unique_ptr<grpc::ClientContext> Context(const Config& c,
                                             Clock::time_point deadline) {
  auto ctx = std::make_unique<grpc::ClientContext>();
  if (!c.token.empty()) ctx->AddMetadata("authorization", "Bearer " + c.token);
  // A restarting server (scripts/soak kills it) is waited for, not failed.
  ctx->set_wait_for_ready(true);
  ctx->set_deadline(std::chrono::system_clock::now() +
                    (deadline - Clock::now()));
  return ctx;
}

// The server went away (killed, restarting): the same request is sent again.
bool Transient(const grpc::Status& s) {
  switch (s.error_code()) {
    case grpc::StatusCode::UNAVAILABLE:
    case grpc::StatusCode::DEADLINE_EXCEEDED:
    case grpc::StatusCode::ABORTED:
    case grpc::StatusCode::UNKNOWN:
      return true;
    default:
      return false;
  }
}

void Count(std::map<std::string, int>* counts, const std::string& what,
           Stats* stats) {
  std::lock_guard<std::mutex> lock(stats->mu);
  ++(*counts)[what];
}

// One job as a careful backend client runs it: submit under an idempotency
// key, sent again while the server is away (one job however often), then
// watch it to its end, resuming after the last event seen when the stream
// breaks. Records into `stats`.
void RunOne(const Config& c, pb::MaterialGan::Stub* stub,
            const std::map<std::string, std::string>& files, uint64_t seed,
            Clock::time_point give_up, Stats* stats) {
  Clock::time_point t0 = Clock::now();
  pb::SubmitHeader header;
  header.mutable_options()->set_method(
      c.method == "perpixel" ? pb::PERPIXEL : pb::MATERIALGAN);
  header.mutable_options()->set_iterations(c.iterations);
  header.mutable_options()->set_working_resolution(c.resolution);
  if (c.no_refine) header.mutable_options()->add_refine_resolutions(0);
  if (!c.allow_cache) header.mutable_options()->set_seed(seed);
  // The key doubles as the label, so a listing shows a duplicate.
  const std::string key =
      "lt" + std::to_string(getpid()) + "-" + std::to_string(seed);
  header.set_idempotency_key(key);
  header.set_label(key);
  pb::Job job;
  grpc::Status s;
  for (int attempt = 0;; ++attempt) {
    if (attempt > 0) Count(&stats->retries, "submit", stats);
    auto ctx = Context(c, std::min(give_up, Clock::now() + kCallTimeout));
    s = mg::client::UploadBytes(stub, ctx.get(), header, files, &job);
    if (s.ok() || !Transient(s) || Clock::now() >= give_up) break;
  }
  double accept = std::chrono::duration<double>(Clock::now() - t0).count();
  if (!s.ok()) {
    Count(&stats->errors, "submit code " + std::to_string(s.error_code()),
          stats);
    // A refusal (queue full, quota) answers at once: no busy loop.
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    return;
  }
  if (stats->ids.is_open()) {
    std::lock_guard<std::mutex> lock(stats->mu);
    stats->ids << job.id() << std::endl;  // flushed: the run may be killed
  }
  pb::WatchJobRequest wreq;
  wreq.set_id(job.id());
  pb::JobState last = pb::JOB_STATE_UNSPECIFIED;
  const Clock::time_point watch_deadline = Clock::now() + kWatchTimeout;
  for (int attempt = 0;; ++attempt) {
    if (attempt > 0) Count(&stats->retries, "watch", stats);
    auto ctx = Context(c, watch_deadline);
    auto reader = stub->WatchJob(ctx.get(), wreq);
    pb::JobEvent e;
    while (reader->Read(&e)) {
      wreq.set_after_seq(e.seq());
      if (e.kind() == pb::STATE) last = e.state();
    }
    s = reader->Finish();
    if (s.ok() || !Transient(s) || Clock::now() >= watch_deadline) break;
  }
  double total = std::chrono::duration<double>(Clock::now() - t0).count();
  std::lock_guard<std::mutex> lock(stats->mu);
  stats->accept_s.push_back(accept);
  if (!s.ok()) {
    ++stats->errors["watch code " + std::to_string(s.error_code())];
  } else if (last != pb::SUCCEEDED) {
    ++stats->errors["job " + pb::JobState_Name(last)];
  } else {
    ++stats->succeeded;
    stats->total_s.push_back(total);
  }
}

// {"key":n,...}; keys are ASCII without quotes.
std::string JsonCounts(const std::map<std::string, int>& counts) {
  std::string out = "{";
  for (const auto& [k, n] : counts) {
    if (out.size() > 1) out += ",";
    out += "\"" + k + "\":" + std::to_string(n);
  }
  return out + "}";
}

}  // namespace

int main(int argc, char** argv) {
  Config c;
  CLI::App app{"mgloadtest: concurrent submit+watch load against mgserver"};
  app.add_option("--server", c.server)->capture_default_str();
  app.add_option("--token", c.token);
  app.add_option("--capture", c.capture, "registered capture folder")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("--clients", c.clients)->capture_default_str();
  app.add_option("--duration", c.duration_s, "seconds of new submissions")
      ->capture_default_str();
  app.add_option("--method", c.method)
      ->check(CLI::IsMember({"perpixel", "materialgan"}));
  app.add_option("--iterations", c.iterations)->capture_default_str();
  app.add_option("--resolution", c.resolution,
                 "working resolution (0: default)");
  app.add_flag("--allow-cache", c.allow_cache,
               "identical submissions (cache hits) instead of distinct seeds");
  app.add_flag("--json", c.json, "one JSON report line");
  app.add_flag("--no-refine", c.no_refine,
               "fit at the working resolution only (refine_resolutions [0])");
  app.add_option("--ids-file", c.ids_file,
                 "append every accepted job id to this file");
  app.set_version_flag("--version", std::string("mgloadtest ") + mg::kVersion);
  CLI11_PARSE(app, argc, argv);

  const auto files = ReadCapture(c.capture);
  Stats stats;
  if (!c.ids_file.empty()) {
    stats.ids.open(c.ids_file, std::ios::app);
    if (!stats.ids) {
      std::cerr << "mgloadtest: cannot write " << c.ids_file << "\n";
      return 2;
    }
  }
  std::atomic<uint64_t> seed{1};
  // Reconnects within a second of a restarted server (scripts/soak kills
  // it), instead of gRPC's default back-off of up to two minutes.
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 200);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 1000);
  auto channel = grpc::CreateCustomChannel(
      c.server, grpc::InsecureChannelCredentials(), args);
  Clock::time_point start = Clock::now();
  Clock::time_point stop =
      start +
      std::chrono::milliseconds(static_cast<int64_t>(c.duration_s * 1000));
  std::vector<std::thread> clients;
  for (int i = 0; i < c.clients; ++i) {
    clients.emplace_back([&] {
      auto stub = pb::MaterialGan::NewStub(channel);
      while (Clock::now() < stop) {
        RunOne(c, stub.get(), files, seed++, stop + kSubmitGrace, &stats);
      }
    });
  }
  for (auto& t : clients) t.join();
  double elapsed = std::chrono::duration<double>(Clock::now() - start).count();

  int errors = 0;
  for (const auto& [k, n] : stats.errors) errors += n;
  double throughput = stats.succeeded / elapsed;
  if (c.json) {
    std::cout << "{\"clients\":" << c.clients << ",\"seconds\":" << elapsed
              << ",\"succeeded\":" << stats.succeeded
              << ",\"errors\":" << errors
              << ",\"jobs_per_second\":" << throughput
              << ",\"accept_p50_s\":" << Percentile(stats.accept_s, 50)
              << ",\"accept_p99_s\":" << Percentile(stats.accept_s, 99)
              << ",\"total_p50_s\":" << Percentile(stats.total_s, 50)
              << ",\"total_p90_s\":" << Percentile(stats.total_s, 90)
              << ",\"total_p99_s\":" << Percentile(stats.total_s, 99)
              << ",\"errors_by_kind\":" << JsonCounts(stats.errors)
              << ",\"retries\":" << JsonCounts(stats.retries) << "}\n";
  } else {
    std::cout << "clients " << c.clients << ", " << elapsed << " s\n"
              << "succeeded " << stats.succeeded << " (" << throughput
              << " jobs/s), errors " << errors << "\n"
              << "accept latency p50 " << Percentile(stats.accept_s, 50)
              << " s, p90 " << Percentile(stats.accept_s, 90) << " s, p99 "
              << Percentile(stats.accept_s, 99) << " s\n"
              << "end-to-end latency p50 " << Percentile(stats.total_s, 50)
              << " s, p90 " << Percentile(stats.total_s, 90) << " s, p99 "
              << Percentile(stats.total_s, 99) << " s\n";
    for (const auto& [k, n] : stats.errors)
      std::cout << "  " << k << ": " << n << "\n";
    for (const auto& [k, n] : stats.retries)
      std::cout << "  " << k << " retried (server away): " << n << "\n";
  }
  return errors == 0 ? 0 : 1;
}
