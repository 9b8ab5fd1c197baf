// Runs a shell command line and keeps what it printed (the examples and the
// schema validator are scripts, run as a user would).
#pragma once

#include <string>

namespace mg::testing {

struct ShellResult {
  int exit_code = -1;  // -1: did not start or did not exit normally
  std::string output;  // stdout and stderr
};

ShellResult RunShell(const std::string& command);

}  // namespace mg::testing
