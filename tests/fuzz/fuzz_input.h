// Fuzz inputs as files: the parsers under test read paths, as the server
// does. Files live in a per-process folder on /dev/shm when there is one.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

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

}  // namespace mg::fuzz
