// A throw-away PostgreSQL for tests: initdb + pg_ctl from Debian's
// postgresql package in a temporary folder, on a free loopback port, as the
// unprivileged user `nobody` when the tests run as root (PostgreSQL refuses
// to run as root).
#pragma once

#include <memory>
#include <string>

namespace mg::testing {

class PostgresServer {
 public:
  // Null when PostgreSQL is not installed or does not start; *why says so.
  static std::unique_ptr<PostgresServer> Start(std::string* why);
  ~PostgresServer();  // stops it at once and removes its files

  // A fresh, empty database and its postgresql:// URL.
  std::string NewDatabase();
  // Fast shutdown (clients are disconnected) and start on the same port.
  bool Restart();
  // The same in two steps, for a test that runs while it is down.
  bool Stop();
  bool StartAgain();

 private:
  PostgresServer(std::string dir, int port) : dir_(dir), port_(port) {}
  bool Ctl(const std::string& args, std::string* output = nullptr) const;

  std::string dir_;
  int port_;
  int databases_ = 0;
};

// The directory of PostgreSQL's programs, or "" when it is not installed.
std::string PostgresBinDir();

// Whether MG_ALLOW_NO_POSTGRES=1 lets MG_REQUIRE_POSTGRES skip.
bool PostgresSkipAllowed();

}  // namespace mg::testing

// Starts `server` or fails the test, naming why: the suite installs
// PostgreSQL itself (scripts/setup), so a missing one is a broken set-up, in
// ctest and when a test binary runs alone. MG_ALLOW_NO_POSTGRES=1 skips
// instead, for a developer machine without it.
#define MG_REQUIRE_POSTGRES(server)                                    \
  do {                                                                 \
    std::string why_;                                                  \
    server = ::mg::testing::PostgresServer::Start(&why_);              \
    if (!server) {                                                     \
      if (::mg::testing::PostgresSkipAllowed())                        \
        GTEST_SKIP() << "PostgreSQL unavailable: " << why_;            \
      FAIL() << "PostgreSQL unavailable: " << why_                     \
             << " (MG_ALLOW_NO_POSTGRES=1 skips these tests instead)"; \
    }                                                                  \
  } while (0)
