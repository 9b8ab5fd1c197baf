// Helpers for the deployment tests: run a command, run check_deploy.py, read
// files, and make temporary folders. Paths are rooted at the source tree.
#pragma once

#include <string>
#include <vector>

namespace mg::deploy_test {

struct CommandResult {
  int exit_code = -1;  // -1 when the command could not run or was signalled
  std::string output;  // stdout and stderr together
};

// Runs ARGV (no shell); stdin from /dev/null unless INPUT_FILE is given.
CommandResult RunCommand(const std::vector<std::string>& argv,
                         const std::string& input_file = "");

std::string SourcePath(const std::string& relative);
std::string BinaryPath(const std::string& relative);
bool IsExecutable(const std::string& path);
std::string ReadFile(const std::string& path);
void WriteFile(const std::string& path, const std::string& text);

// Runs tests/deploy/check_deploy.py CHECK ARGS... against the source tree.
CommandResult Check(const std::string& check,
                    const std::vector<std::string>& args = {});

// A fresh folder under $TMPDIR, removed with its contents on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace mg::deploy_test
