#include "tests/service/harness.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <sstream>
#include <thread>

#include "client/upload.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "tests/service/postgres_server.h"
#include "tests/service/summary_schema.h"

namespace mg::testing {

namespace fs = std::filesystem;

int FreePort() {
  int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
  socklen_t len = sizeof(addr);
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  close(fd);
  return ntohs(addr.sin_port);
}

std::string MakeTempDir(const std::string& prefix) {
  std::string tmpl = (fs::temp_directory_path() / (prefix + "XXXXXX")).string();
  return mkdtemp(tmpl.data());
}

void RemoveTree(const std::string& dir) {
  constexpr int kAttempts = 5;
  for (int i = 0; i < kAttempts; ++i) {
    std::error_code ec;
    fs::remove_all(dir, ec);
    if (!ec) return;
  }
}

namespace {

pid_t Spawn(const std::vector<std::string>& argv, const std::string& out,
            const std::string& err,
            const std::map<std::string, std::string>& env) {
  pid_t pid = fork();
  if (pid == 0) {
    int o = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    int e =
        err == out ? o : open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(o, 1);
    dup2(e, 2);
    for (const auto& [k, v] : env) setenv(k.c_str(), v.c_str(), 1);
    // The test process blocks nothing, but make sure signals are default.
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  return pid;
}

// Reconnect quickly: the server comes up while the test already polls it.
// gRPC's minimum reconnect backoff is also the least time one connection
// attempt gets: at 50 ms a loaded machine's handshake timed out
// ("connection attempt timed out before receiving SETTINGS frame").
std::shared_ptr<grpc::Channel> FastChannel(const std::string& address) {
  constexpr int kConnectAttemptMs = 20'000;  // gRPC's default
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 50);
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, kConnectAttemptMs);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 200);
  // Every summary a test receives is checked against the published schema
  // (tests/service/summary_schema.h).
  std::vector<
      std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>>
      interceptors;
  interceptors.push_back(SummaryRecorder());
  return grpc::experimental::CreateCustomChannelWithInterceptors(
      address, grpc::InsecureChannelCredentials(), args,
      std::move(interceptors));
}

// MG_TEST_STORE=postgresql: a server started without --store keeps its jobs
// in a throw-away PostgreSQL instead of its data dir's SQLite file, one
// database per data dir, so that a restarted server finds its jobs again.
// ctest runs the tenant and quota suites so (tests/CMakeLists.txt). "" with
// *why set when PostgreSQL does not start.
std::string TestStoreUrl(const std::string& data_dir, std::string* why) {
  static std::mutex mu;
  static std::unique_ptr<PostgresServer> pg;
  static std::map<std::string, std::string> urls;
  std::lock_guard<std::mutex> lock(mu);
  if (!pg) pg = PostgresServer::Start(why);
  if (!pg) return "";
  std::string& url = urls[data_dir];
  if (url.empty()) url = pg->NewDatabase();
  return url;
}

bool OnTestPostgres() {
  const char* store = std::getenv("MG_TEST_STORE");
  return store && std::string(store) == "postgresql";
}

}  // namespace

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

ServerProcess::ServerProcess(std::string data_dir,
                             std::vector<std::string> args,
                             std::string log_path)
    : data_dir_(std::move(data_dir)),
      log_(log_path.empty() ? data_dir_ + ".log" : std::move(log_path)),
      args_(std::move(args)) {}

ServerProcess::~ServerProcess() { Kill9(); }

bool ServerProcess::Start() {
  // FreePort's ports are free only when it checks: a server of a test run in
  // parallel may bind one first. This server then exits at start-up and
  // tries again on other ports.
  constexpr int kAttempts = 5;
  for (int i = 0; i < kAttempts; ++i) {
    switch (StartOnce()) {
      case Started::kServing:
        return true;
      case Started::kFailed:
        return false;
      case Started::kPortTaken:
        break;
    }
  }
  return false;
}

ServerProcess::Started ServerProcess::StartOnce() {
  port_ = FreePort();
  metrics_port_ = FreePort();
  std::vector<std::string> argv = {
      std::string(MG_BINARY_DIR) + "/server/mgserver",
      "--listen",
      address(),
      "--data",
      data_dir_,
      "--metrics-listen",
      "127.0.0.1:" + std::to_string(metrics_port_),
      "--threads-per-worker",
      "1",
      "--shutdown-grace-seconds",
      "0"};
  // A small relit preview keeps every job's write stage short; the preview
  // test asks for the default size itself.
  if (std::find(args_.begin(), args_.end(), "--preview-resolution") ==
      args_.end()) {
    argv.insert(argv.end(), {"--preview-resolution", "64"});
  }
  argv.insert(argv.end(), args_.begin(), args_.end());
  if (OnTestPostgres() &&
      std::find(args_.begin(), args_.end(), "--store") == args_.end()) {
    std::string why;
    const std::string url = TestStoreUrl(data_dir_, &why);
    if (url.empty()) {
      std::ofstream(log_) << "MG_TEST_STORE=postgresql: " << why << "\n";
      return Started::kFailed;
    }
    argv.insert(argv.end(), {"--store", url});
  }
  pid_ = Spawn(argv, log_, log_, {});
  auto channel = FastChannel(address());
  auto health = grpc::health::v1::Health::NewStub(channel);
  auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < deadline) {
    int status;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      // Both of the server's listeners log this when their port is taken.
      return Slurp(log_).find("cannot listen") != std::string::npos
                 ? Started::kPortTaken
                 : Started::kFailed;  // see log_path()
    }
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::milliseconds(500));
    grpc::health::v1::HealthCheckRequest req;
    grpc::health::v1::HealthCheckResponse resp;
    if (health->Check(&ctx, req, &resp).ok() &&
        resp.status() == grpc::health::v1::HealthCheckResponse::SERVING) {
      return Started::kServing;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return Started::kFailed;
}

void ServerProcess::Kill9() {
  if (pid_ <= 0) return;
  kill(pid_, SIGKILL);
  int status;
  waitpid(pid_, &status, 0);
  pid_ = -1;
}

int ServerProcess::Terminate() {
  if (pid_ <= 0) return -1;
  kill(pid_, SIGTERM);
  int status = 0;
  waitpid(pid_, &status, 0);
  pid_ = -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

bool ServerProcess::DiesWithin(double seconds) {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (pid_ > 0 && std::chrono::steady_clock::now() < deadline) {
    int status;
    if (waitpid(pid_, &status, WNOHANG) == pid_) pid_ = -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return pid_ <= 0;
}

std::unique_ptr<pb::MaterialGan::Stub> ServerProcess::Stub() const {
  return pb::MaterialGan::NewStub(FastChannel(address()));
}

ClientResult RunClient(const std::vector<std::string>& args,
                       const std::map<std::string, std::string>& env) {
  std::string dir = MakeTempDir("mgclient-");
  std::vector<std::string> argv = {std::string(MG_BINARY_DIR) +
                                   "/client/mgclient"};
  argv.insert(argv.end(), args.begin(), args.end());
  pid_t pid = Spawn(argv, dir + "/out", dir + "/err", env);
  int status = 0;
  waitpid(pid, &status, 0);
  ClientResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = Slurp(dir + "/out");
  r.err = Slurp(dir + "/err");
  fs::remove_all(dir);
  return r;
}

void WriteSyntheticCapture(const std::string& dir, int n, int size, int seed) {
  fs::create_directories(dir);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.1f, 0.9f);
  std::ofstream cam(dir + "/camera_pos.txt"), light(dir + "/light_pos.txt");
  for (int i = 0; i < n; ++i) {
    // A smooth gradient per view, so every view differs.
    float a = u(rng), b = u(rng), c = u(rng);
    cv::Mat img(size, size, CV_8UC3);
    for (int y = 0; y < size; ++y) {
      for (int x = 0; x < size; ++x) {
        float fx = static_cast<float>(x) / size,
              fy = static_cast<float>(y) / size;
        img.at<cv::Vec3b>(y, x) =
            cv::Vec3b(static_cast<uchar>(255 * (a * 0.5f + 0.5f * fx)),
                      static_cast<uchar>(255 * (b * 0.5f + 0.5f * fy)),
                      static_cast<uchar>(255 * c));
      }
    }
    char name[16];
    std::snprintf(name, sizeof(name), "/%02d.png", i);
    cv::imwrite(dir + name, img);
    // Cameras on a ring 17 cm above the sample, flash co-located.
    double angle = 2 * M_PI * i / n, radius = i == 0 ? 0.0 : 2.5;
    cam << radius * std::cos(angle) << "," << radius * std::sin(angle)
        << ",17.0\n";
    light << radius * std::cos(angle) << "," << radius * std::sin(angle)
          << ",17.0\n";
  }
  std::ofstream(dir + "/image_size.txt") << "6.8480\n";
  std::ofstream(dir + "/light_power.txt") << "1500.0,1500.0,1500.0\n";
}

bool MakeTinyModel(const std::string& dir, int seed,
                   const std::string& extra_args) {
  const std::string cmd = "/usr/bin/python3 " + std::string(MG_SOURCE_DIR) +
                          "/tests/fixtures/make_tiny_model.py --out " + dir +
                          " --resolution 32 --max-channels 32 --fmaps-base "
                          "512 --seed " +
                          std::to_string(seed) + " " + extra_args + " > " +
                          dir + ".log 2>&1";
  return std::system(cmd.c_str()) == 0;
}

grpc::Status SubmitFiles(pb::MaterialGan::Stub* stub, pb::SubmitHeader header,
                         const std::map<std::string, std::string>& files,
                         pb::Job* job, const std::string& token) {
  auto ctx = Context(token);
  return client::UploadBytes(stub, ctx.get(), std::move(header), files, job);
}

std::map<std::string, std::string> ReadFolder(const std::string& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    files[e.path().filename().string()] = Slurp(e.path().string());
  }
  return files;
}

grpc::Status SubmitCapture(pb::MaterialGan::Stub* stub, const std::string& dir,
                           const pb::JobOptions& options, pb::Job* job) {
  pb::SubmitHeader header;
  *header.mutable_options() = options;
  return SubmitFiles(stub, header, ReadFolder(dir), job);
}

pb::JobOptions PerPixel(int iterations, int resolution) {
  pb::JobOptions o;
  o.set_method(pb::PERPIXEL);
  o.set_iterations(iterations);
  o.set_working_resolution(resolution);
  return o;
}

std::unique_ptr<grpc::ClientContext> Context(const std::string& token) {
  auto ctx = std::make_unique<grpc::ClientContext>();
  if (!token.empty()) ctx->AddMetadata("authorization", "Bearer " + token);
  return ctx;
}

bool WaitForState(pb::MaterialGan::Stub* stub, const std::string& id,
                  pb::JobState state, double seconds, pb::Job* last,
                  const std::string& token) {
  auto deadline = std::chrono::steady_clock::now() +
                  std::chrono::milliseconds(static_cast<int>(seconds * 1000));
  pb::Job job;
  do {
    auto ctx = Context(token);
    pb::GetJobRequest req;
    req.set_id(id);
    if (stub->GetJob(ctx.get(), req, &job).ok() && job.state() == state) {
      if (last) *last = job;
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  } while (std::chrono::steady_clock::now() < deadline);
  if (last) *last = job;
  return false;
}

}  // namespace mg::testing
