// Test harness for the service: starts the real mgserver on a free loopback
// port with a temporary data dir, runs the real mgclient, writes tiny
// synthetic captures.
#pragma once

#include <grpcpp/grpcpp.h>
#include <sys/types.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "materialgan/v1/materialgan.grpc.pb.h"

namespace mg::testing {

namespace pb = ::materialgan::v1;

int FreePort();
std::string MakeTempDir(const std::string& prefix);
// Removes `dir` without throwing. A server still running may rename files
// in it while it is walked (events.tmp -> events), so it retries.
void RemoveTree(const std::string& dir);

class ServerProcess {
 public:
  // `args` are appended to --listen/--data/--metrics-listen. The log goes
  // to `log_path`, by default DATA.log (replicas share one DATA).
  ServerProcess(std::string data_dir, std::vector<std::string> args = {},
                std::string log_path = "");
  ~ServerProcess();  // SIGKILLs a server still running

  // Starts and waits until the health service reports SERVING.
  bool Start();
  void Kill9();
  int Terminate();  // SIGTERM, returns the exit status
  // Whether the server died by itself within `seconds` (then reaped).
  bool DiesWithin(double seconds);

  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  int metrics_port() const { return metrics_port_; }
  const std::string& data_dir() const { return data_dir_; }
  const std::string& log_path() const { return log_; }
  pid_t pid() const { return pid_; }
  std::unique_ptr<pb::MaterialGan::Stub> Stub() const;

 private:
  enum class Started { kServing, kPortTaken, kFailed };
  Started StartOnce();

  std::string data_dir_, log_;
  std::vector<std::string> args_;
  int port_ = 0, metrics_port_ = 0;
  pid_t pid_ = -1;
};

// Sets the job runner's test fault (MG_FAULT_INJECTION,
// server/jobs/job_runner.cc) for the servers started in its scope.
class ScopedFault {
 public:
  explicit ScopedFault(const char* fault) {
    setenv("MG_FAULT_INJECTION", fault, 1);
  }
  ~ScopedFault() { unsetenv("MG_FAULT_INJECTION"); }
};

struct ClientResult {
  int exit_code = -1;
  std::string out, err;
};
ClientResult RunClient(const std::vector<std::string>& args,
                       const std::map<std::string, std::string>& env = {});

// A registered capture: n PNG photos of size x size (smooth random colours
// seeded by `seed`) + camera_pos/light_pos/image_size/light_power.txt.
void WriteSyntheticCapture(const std::string& dir, int n, int size,
                           int seed = 1);

// A random-weight model directory (tests/fixtures/make_tiny_model.py), 32^2
// unless `extra_args` says otherwise (e.g. "--resolution 64 --vgg");
// different seeds give different files. False when the script failed (its
// output is in DIR.log).
bool MakeTinyModel(const std::string& dir, int seed,
                   const std::string& extra_args = "");

// Uploads `files` (name -> bytes) with `header` as mgclient does (see
// client::UploadBytes); returns the status.
grpc::Status SubmitFiles(pb::MaterialGan::Stub* stub, pb::SubmitHeader header,
                         const std::map<std::string, std::string>& files,
                         pb::Job* job, const std::string& token = "");
// A file's bytes; "" when it cannot be read.
std::string Slurp(const std::string& path);
// Reads every file of a capture folder into name -> bytes.
std::map<std::string, std::string> ReadFolder(const std::string& dir);
// Uploads the capture folder `dir` with `options` (SubmitFiles).
grpc::Status SubmitCapture(pb::MaterialGan::Stub* stub, const std::string& dir,
                           const pb::JobOptions& options, pb::Job* job);
pb::JobOptions PerPixel(int iterations, int resolution);

// Polls GetJob until `pred` holds or `seconds` pass.
bool WaitForState(pb::MaterialGan::Stub* stub, const std::string& id,
                  pb::JobState state, double seconds, pb::Job* last = nullptr,
                  const std::string& token = "");
std::unique_ptr<grpc::ClientContext> Context(const std::string& token = "");

}  // namespace mg::testing
