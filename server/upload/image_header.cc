#include "server/upload/image_header.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <vector>

namespace mg::server {

namespace {

uint32_t Be32(const unsigned char* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) |
         (uint32_t{p[2]} << 8) | p[3];
}
uint16_t Be16(const unsigned char* p) {
  return static_cast<uint16_t>((p[0] << 8) | p[1]);
}

Status Bad(const std::string& path, const std::string& why) {
  return InvalidArgumentError("image " + path + ": " + why);
}

// Walks JPEG segments up to the first start-of-frame marker.
StatusOr<ImageDims> JpegDims(std::ifstream& in, const std::string& path) {
  unsigned char buf[8];
  while (in.read(reinterpret_cast<char*>(buf), 2)) {
    if (buf[0] != 0xFF) return Bad(path, "corrupt JPEG segment marker");
    unsigned char marker = buf[1];
    if (marker == 0xFF) {  // fill byte
      in.seekg(-1, std::ios::cur);
      continue;
    }
    if (marker == 0xD8 || (marker >= 0xD0 && marker <= 0xD7)) continue;
    if (!in.read(reinterpret_cast<char*>(buf), 2)) break;
    uint16_t len = Be16(buf);
    if (len < 2) return Bad(path, "corrupt JPEG segment length");
    bool sof = (marker >= 0xC0 && marker <= 0xCF) && marker != 0xC4 &&
               marker != 0xC8 && marker != 0xCC;
    if (sof) {
      if (!in.read(reinterpret_cast<char*>(buf), 5)) break;
      // Precision, height, width.
      ImageDims d{Be16(buf + 3), Be16(buf + 1), buf[0] > 8 ? 2 : 1};
      if (d.width == 0 || d.height == 0) {
        return Bad(path, "JPEG frame has zero size");
      }
      return d;
    }
    in.seekg(len - 2, std::ios::cur);
  }
  return Bad(path, "truncated JPEG (no frame header)");
}

}  // namespace

StatusOr<ImageDims> ReadImageDims(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Bad(path, "cannot be read");
  unsigned char head[24] = {};
  in.read(reinterpret_cast<char*>(head), sizeof(head));
  std::streamsize got = in.gcount();
  static const unsigned char kPng[8] = {0x89, 'P',  'N',  'G',
                                        '\r', '\n', 0x1A, '\n'};
  if (got >= 8 && std::equal(kPng, kPng + 8, head)) {
    if (got < 24 ||
        std::string(reinterpret_cast<char*>(head + 12), 4) != "IHDR") {
      return Bad(path, "truncated PNG (no IHDR header)");
    }
    // IHDR: width, height, then the bit depth.
    unsigned char depth = 0;
    in.read(reinterpret_cast<char*>(&depth), 1);
    ImageDims d{Be32(head + 16), Be32(head + 20), depth == 16 ? 2 : 1};
    if (d.width == 0 || d.height == 0) return Bad(path, "PNG has zero size");
    return d;
  }
  if (got >= 2 && head[0] == 0xFF && head[1] == 0xD8) {
    in.clear();
    in.seekg(2);
    return JpegDims(in, path);
  }
  return Bad(path, "not a PNG or JPEG file (HEIC and others: convert first)");
}

bool HasImageExtension(const std::string& name) {
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  for (const char* ext : {".png", ".jpg", ".jpeg"}) {
    std::string e(ext);
    if (lower.size() > e.size() &&
        lower.compare(lower.size() - e.size(), e.size(), e) == 0) {
      return true;
    }
  }
  return false;
}

}  // namespace mg::server
