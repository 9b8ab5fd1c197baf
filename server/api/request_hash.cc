#include "server/api/request_hash.h"

#include <algorithm>
#include <utility>
#include <vector>

#include "core/engine/sha256.h"
#include "server/jobs/job_options.h"

namespace mg::server {

std::string HeaderHash(const pb::SubmitHeader& header) {
  Sha256 h;
  // Fields are length-prefixed, so no two headers give the same stream.
  auto field = [&h](const std::string& bytes) {
    h.Update(std::to_string(bytes.size()) + ":");
    h.Update(bytes);
  };
  field(NormalizeJobOptions(header.options()).SerializeAsString());
  field(header.has_raw_photos()
            ? "raw:" + header.raw_photos().SerializeAsString()
            : "registered");
  field(header.label());
  std::vector<std::pair<std::string, int64_t>> files;
  for (const pb::FileInfo& f : header.files()) {
    files.emplace_back(f.name(), f.size());
  }
  std::sort(files.begin(), files.end());
  for (const auto& [name, size] : files) {
    field(name);
    field(std::to_string(size));
  }
  return h.HexDigest();
}

std::string RequestHash(const std::string& header_hash,
                        const std::string& content_hash) {
  return header_hash + ":" + content_hash;
}

bool SameHeader(const std::string& request_hash,
                const std::string& header_hash) {
  return request_hash.empty() || request_hash.compare(0, header_hash.size() + 1,
                                                      header_hash + ":") == 0;
}

}  // namespace mg::server
