// SHA-256 (FIPS 180-4) of byte strings and files, as lowercase hex; the
// one implementation for the engine (model manifests) and the server
// (upload digests, result-cache keys).
#pragma once

#include <cstdint>
#include <string>

#include "core/engine/status.h"

namespace mg {

class Sha256 {
 public:
  Sha256();
  void Update(const void* data, size_t size);
  void Update(const std::string& s) { Update(s.data(), s.size()); }
  std::string HexDigest();  // finalises; call once

 private:
  void Block(const unsigned char* p);
  uint32_t h_[8];
  unsigned char buffer_[64];
  size_t buffered_ = 0;
  uint64_t total_bytes_ = 0;
};

std::string Sha256Hex(const std::string& bytes);
StatusOr<std::string> Sha256File(const std::string& path);

}  // namespace mg
