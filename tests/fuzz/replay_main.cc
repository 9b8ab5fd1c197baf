// Replays fuzz inputs through one target's property check on the normal
// build, so ctest runs the committed seeds (tests/fuzz/corpus/TARGET) of
// every target: `fuzz_replay TARGET PATH...`, a folder meaning its files.
// Each *_fuzzer.cc is compiled with its entry point renamed to
// MgFuzz_TARGET (tests/CMakeLists.txt); a broken property traps.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "tests/fuzz/fuzz_input.h"

using FuzzTarget = int (*)(const uint8_t*, size_t);

#define MG_FUZZ_TARGETS(X) \
  X(upload_header)         \
  X(image_header)          \
  X(calibration)           \
  X(capture_json)          \
  X(registration_report)   \
  X(torch_file)

#define MG_DECLARE(name) \
  extern "C" int MgFuzz_##name(const uint8_t* data, size_t size);
MG_FUZZ_TARGETS(MG_DECLARE)
#undef MG_DECLARE

namespace {

namespace fs = std::filesystem;

std::vector<fs::path> InputsIn(const std::vector<std::string>& args) {
  std::vector<fs::path> inputs;
  for (const std::string& arg : args) {
    if (fs::is_directory(arg)) {
      for (const auto& entry : fs::directory_iterator(arg)) {
        if (entry.is_regular_file()) inputs.push_back(entry.path());
      }
    } else {
      inputs.emplace_back(arg);
    }
  }
  std::sort(inputs.begin(), inputs.end());
  return inputs;
}

}  // namespace

int main(int argc, char** argv) {
#define MG_ENTRY(name) {#name, MgFuzz_##name},
  const std::map<std::string, FuzzTarget> targets = {MG_FUZZ_TARGETS(MG_ENTRY)};
#undef MG_ENTRY
  if (argc < 3 || !targets.count(argv[1])) {
    std::fprintf(stderr, "usage: fuzz_replay TARGET PATH...; targets:");
    for (const auto& [name, fn] : targets)
      std::fprintf(stderr, " %s", name.c_str());
    std::fprintf(stderr, "\n");
    return 2;
  }
  const std::vector<fs::path> inputs =
      InputsIn(std::vector<std::string>(argv + 2, argv + argc));
  if (inputs.empty()) {
    std::fprintf(stderr, "fuzz_replay: no inputs in the paths given\n");
    return 2;  // replaying nothing would pass for a test that ran
  }
  for (const fs::path& input : inputs) {
    std::ifstream in(input, std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "fuzz_replay: cannot read %s\n", input.c_str());
      return 2;
    }
    const std::string bytes((std::istreambuf_iterator<char>(in)),
                            std::istreambuf_iterator<char>());
    std::printf("%s %s (%zu bytes)\n", argv[1], input.c_str(), bytes.size());
    std::fflush(stdout);  // the last line names the input that trapped
    targets.at(argv[1])(reinterpret_cast<const uint8_t*>(bytes.data()),
                        bytes.size());
  }
  fs::remove_all(mg::fuzz::InputDir());
  std::printf("%zu input(s) kept every property\n", inputs.size());
  return 0;
}
