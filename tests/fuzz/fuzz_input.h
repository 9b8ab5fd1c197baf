// Fuzz inputs as files: the parsers under test read paths, as the server
// does. Files live in a per-process folder on /dev/shm when there is one.
// Also the property every refusal keeps.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "core/engine/status.h"

namespace mg::fuzz {

inline const std::string& InputDir() {
  static const std::string dir = [] {
    namespace fs = std::filesystem;
    const fs::path base = fs::exists("/dev/shm") ? fs::path("/dev/shm")
                                                 : fs::temp_directory_path();
    const fs::path d = base / ("mgfuzz-" + std::to_string(getpid()));
    fs::create_directories(d);
    return d.string();
  }();
  return dir;
}

// Writes `size` bytes to InputDir()/name and returns the path.
inline std::string WriteInput(const std::string& name, const void* data,
                              size_t size) {
  const std::string path = InputDir() + "/" + name;
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(static_cast<const char*>(data),
             static_cast<std::streamsize>(size));
  return path;
}

// A refusal a client reads: it says something, at most this much (the
// input's text is quoted in it, so an unbounded quote would show here).
constexpr size_t kMaxErrorBytes = 4096;

// Traps unless `message` is a bounded, non-empty refusal that names
// `subject` (empty: any) and holds no control characters but newlines.
inline void CheckRefusalText(const std::string& message,
                             std::string_view subject = {}) {
  bool kept = !message.empty() && message.size() <= kMaxErrorBytes &&
              (subject.empty() || message.find(subject) != std::string::npos);
  for (unsigned char c : message) {
    kept = kept && (c >= 0x20 || c == '\n') && c != 0x7f;
  }
  if (kept) return;
  std::fprintf(stderr,
               "refusal breaks its property (%zu bytes):", message.size());
  for (unsigned char c : message.substr(0, 512))
    std::fprintf(stderr, " %02x", c);
  std::fprintf(stderr, "\n");
  __builtin_trap();
}

// The same for a failed status of the engine or io (no attached detail).
inline void CheckRefusal(const Status& s, std::string_view subject = {}) {
  if (s.ok()) __builtin_trap();
  CheckRefusalText(s.message(), subject);
}

}  // namespace mg::fuzz
