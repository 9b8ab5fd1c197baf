#include "core/engine/torch_file/zip_archive.h"

#include <algorithm>
#include <array>
#include <cstring>

namespace mg::torch_file {
namespace {

constexpr uint32_t kLocalHeaderSig = 0x04034b50;
constexpr uint32_t kCentralHeaderSig = 0x02014b50;
constexpr uint32_t kEndSig = 0x06054b50;
constexpr uint32_t kZip64EndSig = 0x06064b50;
constexpr uint32_t kZip64LocatorSig = 0x07064b50;
constexpr uint16_t kZip64ExtraId = 0x0001;
constexpr uint64_t kEndRecordSize = 22;
constexpr uint64_t kMaxCommentSize = 0xFFFF;

uint16_t Le16(const unsigned char* p) { return p[0] | (p[1] << 8); }
uint32_t Le32(const unsigned char* p) {
  return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) |
         (uint32_t(p[3]) << 24);
}
uint64_t Le64(const unsigned char* p) {
  return uint64_t(Le32(p)) | (uint64_t(Le32(p + 4)) << 32);
}

std::array<uint32_t, 256> MakeCrcTable() {
  std::array<uint32_t, 256> table{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}

}  // namespace

uint32_t Crc32Update(uint32_t crc, const void* data, size_t size) {
  static const std::array<uint32_t, 256> table = MakeCrcTable();
  const auto* p = static_cast<const unsigned char*>(data);
  uint32_t c = ~crc;
  for (size_t i = 0; i < size; ++i) c = table[(c ^ p[i]) & 0xFF] ^ (c >> 8);
  return ~c;
}

StatusOr<std::unique_ptr<ZipArchive>> ZipArchive::Open(
    const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) return NotFoundError(path + ": cannot open file");
  file.seekg(0, std::ios::end);
  const auto end = file.tellg();
  if (end < 0) return DataLossError(path + ": cannot determine file size");
  std::unique_ptr<ZipArchive> archive(
      new ZipArchive(path, std::move(file), static_cast<uint64_t>(end)));
  MG_RETURN_IF_ERROR(archive->ParseCentralDirectory());
  return archive;
}

Status ZipArchive::ReadAt(uint64_t offset, void* dst, uint64_t size) {
  if (offset > file_size_ || size > file_size_ - offset) {
    return DataLossError(path_ + ": zip structure points past the end of the " +
                         "file (offset " + std::to_string(offset) + " + " +
                         std::to_string(size) + " > " +
                         std::to_string(file_size_) + "); truncated file?");
  }
  file_.clear();
  file_.seekg(static_cast<std::streamoff>(offset));
  file_.read(static_cast<char*>(dst), static_cast<std::streamsize>(size));
  if (!file_) return DataLossError(path_ + ": read error");
  return OkStatus();
}

Status ZipArchive::ParseCentralDirectory() {
  if (file_size_ < kEndRecordSize) {
    return DataLossError(path_ + ": too small to be a zip archive (" +
                         std::to_string(file_size_) + " bytes)");
  }
  // The end record sits in the last 22 + comment bytes.
  const uint64_t tail_size =
      std::min<uint64_t>(file_size_, kEndRecordSize + kMaxCommentSize);
  std::vector<unsigned char> tail(tail_size);
  MG_RETURN_IF_ERROR(ReadAt(file_size_ - tail_size, tail.data(), tail_size));
  int64_t end_pos = -1;
  for (int64_t i = int64_t(tail_size - kEndRecordSize); i >= 0; --i) {
    if (Le32(&tail[i]) == kEndSig) {
      end_pos = i;
      break;
    }
  }
  if (end_pos < 0) {
    return DataLossError(path_ +
                         ": zip end-of-central-directory record not found "
                         "(truncated or not a zip file)");
  }
  const unsigned char* eocd = &tail[end_pos];
  uint64_t entries = Le16(eocd + 10);
  uint64_t cd_size = Le32(eocd + 12);
  uint64_t cd_offset = Le32(eocd + 16);
  const uint64_t eocd_abs = file_size_ - tail_size + uint64_t(end_pos);
  if (eocd_abs >= 20) {
    unsigned char loc[20];
    MG_RETURN_IF_ERROR(ReadAt(eocd_abs - 20, loc, 20));
    if (Le32(loc) == kZip64LocatorSig) {
      unsigned char rec[56];
      MG_RETURN_IF_ERROR(ReadAt(Le64(loc + 8), rec, 56));
      if (Le32(rec) != kZip64EndSig) {
        return DataLossError(path_ + ": corrupt zip64 end record");
      }
      entries = Le64(rec + 32);
      cd_size = Le64(rec + 40);
      cd_offset = Le64(rec + 48);
    }
  }
  if (cd_offset > file_size_ || cd_size > file_size_ - cd_offset) {
    return DataLossError(path_ + ": zip central directory lies outside the " +
                         "file; truncated or corrupt archive");
  }
  std::vector<unsigned char> cd(cd_size);
  MG_RETURN_IF_ERROR(ReadAt(cd_offset, cd.data(), cd_size));
  uint64_t pos = 0;
  for (uint64_t e = 0; e < entries; ++e) {
    if (pos + 46 > cd_size || Le32(&cd[pos]) != kCentralHeaderSig) {
      return DataLossError(path_ + ": corrupt zip central directory entry " +
                           std::to_string(e));
    }
    const unsigned char* h = &cd[pos];
    const uint16_t flags = Le16(h + 8);
    const uint16_t method = Le16(h + 10);
    ZipMember member;
    member.crc32 = Le32(h + 16);
    uint64_t csize = Le32(h + 20);
    uint64_t usize = Le32(h + 24);
    const uint16_t name_len = Le16(h + 28);
    const uint16_t extra_len = Le16(h + 30);
    const uint16_t comment_len = Le16(h + 32);
    uint64_t local_offset = Le32(h + 42);
    if (pos + 46 + name_len + extra_len + comment_len > cd_size) {
      return DataLossError(path_ + ": corrupt zip central directory entry " +
                           std::to_string(e));
    }
    member.name.assign(reinterpret_cast<const char*>(h + 46), name_len);
    // zip64 extra field: 64-bit values for the fields saturated at 0xFFFFFFFF.
    const unsigned char* extra = h + 46 + name_len;
    for (uint32_t x = 0; x + 4 <= extra_len;) {
      const uint16_t id = Le16(extra + x);
      const uint16_t len = Le16(extra + x + 2);
      if (x + 4 + len > extra_len) break;
      if (id == kZip64ExtraId) {
        const unsigned char* f = extra + x + 4;
        uint32_t used = 0;
        auto take = [&](uint64_t& v) {
          if (v == 0xFFFFFFFFu && used + 8 <= len) {
            v = Le64(f + used);
            used += 8;
          }
        };
        take(usize);
        take(csize);
        take(local_offset);
      }
      x += 4 + len;
    }
    if (flags & 1) {
      return UnimplementedError(path_ + ": zip member '" + member.name +
                                "' is encrypted");
    }
    if (method != 0 || csize != usize) {
      return UnimplementedError(
          path_ + ": zip member '" + member.name + "' is compressed (method " +
          std::to_string(method) + "); torch.save writes stored members only");
    }
    member.size = usize;
    MG_RETURN_IF_ERROR(ResolveDataOffset(member, local_offset));
    names_.push_back(member.name);
    members_[member.name] = member;
    pos += 46 + name_len + extra_len + comment_len;
  }
  return OkStatus();
}

Status ZipArchive::ResolveDataOffset(ZipMember& member,
                                     uint64_t local_header_offset) {
  unsigned char h[30];
  MG_RETURN_IF_ERROR(ReadAt(local_header_offset, h, 30));
  if (Le32(h) != kLocalHeaderSig) {
    return DataLossError(path_ + ": corrupt zip local header for '" +
                         member.name + "'");
  }
  member.data_offset = local_header_offset + 30 + Le16(h + 26) + Le16(h + 28);
  if (member.data_offset > file_size_ ||
      member.size > file_size_ - member.data_offset) {
    return DataLossError(path_ + ": zip member '" + member.name +
                         "' extends past the end of the file; truncated?");
  }
  return OkStatus();
}

const ZipMember* ZipArchive::Find(const std::string& name) const {
  auto it = members_.find(name);
  return it == members_.end() ? nullptr : &it->second;
}

Status ZipArchive::ReadInto(const ZipMember& member, void* dst) {
  MG_RETURN_IF_ERROR(ReadAt(member.data_offset, dst, member.size));
  if (Crc32Update(0, dst, member.size) != member.crc32) {
    return DataLossError(path_ + ": CRC-32 mismatch in zip member '" +
                         member.name + "' (corrupt file)");
  }
  return OkStatus();
}

StatusOr<std::string> ZipArchive::ReadString(const ZipMember& member) {
  std::string out(member.size, '\0');
  MG_RETURN_IF_ERROR(ReadInto(member, out.data()));
  return out;
}

}  // namespace mg::torch_file
