#include "server/jobs/cache_key.h"

#include "core/engine/sha256.h"
#include "server/jobs/job_options.h"

namespace mg::server {
namespace {

std::string ModelHash(const std::string& model_fingerprint) {
  Sha256 h;
  h.Update(model_fingerprint);
  return h.HexDigest();
}

}  // namespace

std::string CacheKey(const JobRecord& r, const std::string& content_hash,
                     const std::string& model_fingerprint) {
  Sha256 key;
  key.Update(r.tenant);
  key.Update("\0", 1);
  std::string opts;
  r.job.options().SerializeToString(&opts);
  key.Update(opts);
  key.Update(r.job.raw_photos() ? r.raw_photos.SerializeAsString()
                                : std::string("registered"));
  key.Update(content_hash);
  std::string submission = key.HexDigest();
  if (!NeedsModel(r.job.options())) return submission;
  return submission + "@" + ModelHash(model_fingerprint);
}

std::string RekeyForModel(const std::string& key,
                          const std::string& model_fingerprint) {
  const size_t at = key.find('@');
  if (at == std::string::npos) return key;
  return key.substr(0, at + 1) + ModelHash(model_fingerprint);
}

}  // namespace mg::server
