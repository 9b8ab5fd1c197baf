#include "tests/service/postgres_server.h"

#include <pwd.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/service/harness.h"

namespace mg::testing {

namespace fs = std::filesystem;

namespace {

// Debian installs one major version; scripts/packages.txt names 15.
constexpr char kBinDir[] = "/usr/lib/postgresql/15/bin";
constexpr char kUnprivileged[] = "nobody";
constexpr char kUser[] = "mg";

// Runs `command` (as `nobody` when root), capturing its output.
bool RunAs(const std::string& command, std::string* output) {
  std::string line = command + " 2>&1";
  if (geteuid() == 0) {
    line = std::string("runuser -u ") + kUnprivileged + " -- sh -c '" +
           command + "' 2>&1";
  }
  FILE* pipe = popen(line.c_str(), "r");
  if (!pipe) return false;
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), pipe)) > 0) out.append(buf, n);
  if (output) *output = out;
  return pclose(pipe) == 0;
}

// An initialised cluster shared by the tests of this machine (initdb once,
// under a lock for test processes that start together); "" on failure.
std::string Template(const std::string& bin, std::string* out) {
  const std::string root = (fs::temp_directory_path() /
                            ("mg-pg15-template-" + std::to_string(geteuid())))
                               .string();
  const std::string cluster = root + "/data";
  fs::create_directories(root);
  if (geteuid() == 0) {
    passwd* pw = getpwnam(kUnprivileged);
    if (!pw || chown(root.c_str(), pw->pw_uid, pw->pw_gid) != 0) return "";
  }
  if (fs::exists(cluster + "/PG_VERSION")) return cluster;
  const std::string partial = root + "/partial";
  if (!RunAs("flock " + root + "/.lock sh -c \"test -e " + cluster +
                 "/PG_VERSION || (rm -rf " + partial + " && " + bin +
                 "/initdb -D " + partial + " -U " + kUser +
                 " --auth=trust -E UTF8 --no-sync && mv " + partial + " " +
                 cluster + ")\"",
             out)) {
    return "";
  }
  return cluster;
}

}  // namespace

std::string PostgresBinDir() {
  return fs::exists(std::string(kBinDir) + "/initdb") ? kBinDir : "";
}

std::unique_ptr<PostgresServer> PostgresServer::Start(std::string* why) {
  const std::string bin = PostgresBinDir();
  if (bin.empty()) {
    *why = std::string(kBinDir) +
           "/initdb not found; scripts/setup installs package postgresql";
    return nullptr;
  }
  const std::string dir = MakeTempDir("mg-pg-");
  if (geteuid() == 0) {
    passwd* pw = getpwnam(kUnprivileged);
    if (!pw || chown(dir.c_str(), pw->pw_uid, pw->pw_gid) != 0) {
      *why = std::string("cannot hand ") + dir + " to user " + kUnprivileged;
      return nullptr;
    }
  }
  std::string out;
  const std::string cluster = Template(bin, &out);
  if (cluster.empty()) {
    *why = "initdb failed: " + out;
    fs::remove_all(dir);
    return nullptr;
  }
  // A copy of the initialised cluster: initdb takes seconds, a copy does not.
  if (std::system(("cp -a " + cluster + " " + dir + "/data").c_str()) != 0) {
    *why = "cannot copy " + cluster;
    fs::remove_all(dir);
    return nullptr;
  }
  // Durability is not under test here: fsync off keeps the tests fast.
  std::ofstream(dir + "/data/postgresql.conf", std::ios::app)
      << "fsync = off\nsynchronous_commit = off\nfull_page_writes = off\n"
      << "listen_addresses = '127.0.0.1'\nunix_socket_directories = '" << dir
      << "'\nmax_connections = 200\n";
  constexpr int kAttempts = 3;  // a port another test takes first
  for (int i = 0; i < kAttempts; ++i) {
    std::unique_ptr<PostgresServer> server(new PostgresServer(dir, FreePort()));
    if (server->Ctl("start", &out)) return server;
    server->dir_.clear();  // keep the folder for the next attempt
  }
  *why = "pg_ctl start failed: " + out;
  fs::remove_all(dir);
  return nullptr;
}

PostgresServer::~PostgresServer() {
  if (dir_.empty()) return;
  Ctl("stop -m immediate");
  fs::remove_all(dir_);
}

bool PostgresServer::Ctl(const std::string& args, std::string* output) const {
  return RunAs(PostgresBinDir() + "/pg_ctl -D " + dir_ + "/data -l " + dir_ +
                   "/log -w -o \"-p " + std::to_string(port_) + "\" " + args,
               output);
}

std::string PostgresServer::NewDatabase() {
  // The first is initdb's own: no createdb round trip.
  std::string name = "postgres";
  if (databases_++ > 0) {
    name = "mg" + std::to_string(databases_);
    RunAs(PostgresBinDir() + "/createdb -h 127.0.0.1 -p " +
              std::to_string(port_) + " -U " + kUser + " " + name,
          nullptr);
  }
  return std::string("postgresql://") + kUser +
         "@127.0.0.1:" + std::to_string(port_) + "/" + name;
}

bool PostgresServer::Restart() { return Ctl("restart -m fast"); }
bool PostgresServer::Stop() { return Ctl("stop -m fast"); }
bool PostgresServer::StartAgain() { return Ctl("start"); }

bool PostgresSkipAllowed() {
  const char* allow = std::getenv("MG_ALLOW_NO_POSTGRES");
  return allow != nullptr && std::string(allow) == "1";
}

}  // namespace mg::testing
