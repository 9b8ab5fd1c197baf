// What an idempotency key stands for: a resubmission with the key must send
// the same request. The hash has two parts, so that a header that differs
// is refused before its upload and identical bytes are checked after it.
#pragma once

#include <string>

#include "materialgan/v1/materialgan.pb.h"

namespace mg::server {

namespace pb = ::materialgan::v1;

// Options (with defaults filled), raw-photo settings, label and the listed
// (name, size) pairs, as hex.
std::string HeaderHash(const pb::SubmitHeader& header);
// "<header hash>:<content hash>" (content: UploadReceiver::ContentHash).
std::string RequestHash(const std::string& header_hash,
                        const std::string& content_hash);
// False when `request_hash` (a stored job's) was made from another header;
// records from before request hashes (empty) match every header.
bool SameHeader(const std::string& request_hash,
                const std::string& header_hash);

}  // namespace mg::server
