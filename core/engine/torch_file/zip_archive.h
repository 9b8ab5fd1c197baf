// Minimal reader for the zip container torch.save writes: stored
// (uncompressed) members, zip64 sizes and offsets, CRC-32 checked on read.
#pragma once

#include <cstdint>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/engine/status.h"

namespace mg::torch_file {

struct ZipMember {
  std::string name;
  uint64_t data_offset = 0;  // absolute offset of the member's bytes
  uint64_t size = 0;
  uint32_t crc32 = 0;
};

class ZipArchive {
 public:
  // Parses the central directory; errors name the file and the problem.
  static StatusOr<std::unique_ptr<ZipArchive>> Open(const std::string& path);

  const std::vector<std::string>& names() const { return names_; }
  const ZipMember* Find(const std::string& name) const;
  // Reads a whole member into `dst` (exactly member.size bytes), CRC checked.
  Status ReadInto(const ZipMember& member, void* dst);
  StatusOr<std::string> ReadString(const ZipMember& member);

 private:
  ZipArchive(std::string path, std::ifstream file, uint64_t file_size)
      : path_(std::move(path)), file_(std::move(file)), file_size_(file_size) {}
  Status ReadAt(uint64_t offset, void* dst, uint64_t size);
  Status ParseCentralDirectory();
  Status ResolveDataOffset(ZipMember& member, uint64_t local_header_offset);

  std::string path_;
  std::ifstream file_;
  uint64_t file_size_;
  std::map<std::string, ZipMember> members_;
  std::vector<std::string> names_;  // directory order
};

// Standard CRC-32 (polynomial 0xEDB88320), incremental.
uint32_t Crc32Update(uint32_t crc, const void* data, size_t size);

}  // namespace mg::torch_file
