// Runs a tool of this build and keeps what it printed, for the device tests.
#pragma once

#include <cstdio>
#include <string>

namespace mg::device_test {

struct Ran {
  int exit_code = -1;
  std::string output;  // stdout and stderr
  double seconds = 0;
};

// `command` through /bin/sh, stderr joined to stdout.
Ran RunShell(const std::string& command);

// Paths of this build's tools and of the source tree.
std::string Tool(const std::string& relative);  // e.g. "tools/mgrecon"
std::string Source(const std::string& relative);

}  // namespace mg::device_test
