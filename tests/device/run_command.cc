#include "tests/device/run_command.h"

#include <sys/wait.h>

#include <array>
#include <chrono>

namespace mg::device_test {

Ran RunShell(const std::string& command) {
  Ran r;
  const auto t0 = std::chrono::steady_clock::now();
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buffer{};
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    r.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  return r;
}

std::string Tool(const std::string& relative) {
  return std::string(MG_BINARY_DIR) + "/" + relative;
}

std::string Source(const std::string& relative) {
  return std::string(MG_SOURCE_DIR) + "/" + relative;
}

}  // namespace mg::device_test
