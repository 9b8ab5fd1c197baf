// Streaming SHA-256 (OpenSSL) for result-cache keys.
#pragma once

#include <memory>
#include <string>

namespace mg::server {

class Sha256 {
 public:
  Sha256();
  ~Sha256();
  void Update(const void* data, size_t size);
  void Update(const std::string& s) { Update(s.data(), s.size()); }
  std::string HexDigest();  // finishes; call once

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mg::server
