// Receives a job's input files chunk by chunk straight to a staging folder.
// Limits (image count, bytes, pixels) are checked against the header's
// declared sizes before any data is accepted, and every chunk is checked
// against the declaration, so memory never holds more than one chunk.
#pragma once

#include <cstdint>
#include <fstream>
#include <map>
#include <memory>
#include <string>

#include "core/engine/sha256.h"
#include "core/engine/status.h"
#include "materialgan/v1/materialgan.pb.h"

namespace mg::server {

namespace pb = ::materialgan::v1;

struct UploadLimits {
  int max_images = 64;
  int64_t max_bytes = int64_t{512} << 20;
  int64_t max_pixels = 50'000'000;
  int max_label_bytes = 256;
  int max_idempotency_key_bytes = 128;
};

// File names longer than this are refused (most file systems' limit).
constexpr int kMaxFileNameBytes = 255;

// The calibration files of a registered capture (shared/captures format).
extern const char* const kCalibrationFiles[4];

class UploadReceiver {
 public:
  UploadReceiver(const pb::SubmitHeader& header, std::string staging_dir,
                 const UploadLimits& limits);

  // Names, counts, declared sizes, label and idempotency key:
  // INVALID_ARGUMENT naming the field for malformed or over-long values,
  // RESOURCE_EXHAUSTED for the server's image, pixel and byte limits.
  Status CheckHeader() const;
  Status Open();  // creates the staging folder
  Status Write(const pb::FileChunk& chunk);
  // Every declared file complete; image headers within limits and (for
  // registered captures) all the same size.
  Status Finish();

  int num_images() const { return num_images_; }
  int64_t declared_bytes() const { return declared_bytes_; }
  int64_t received_bytes() const { return received_bytes_; }
  // SHA-256 over the sorted (name, content hash) pairs: identical uploads
  // give identical keys.
  std::string ContentHash() const;

 private:
  struct File {
    int64_t declared = 0, received = 0;
    std::unique_ptr<std::ofstream> out;
    std::unique_ptr<Sha256> hash;
    std::string digest;
  };
  const pb::SubmitHeader& header_;
  std::string dir_;
  UploadLimits limits_;
  std::map<std::string, File> files_;
  int num_images_ = 0;
  int64_t declared_bytes_ = 0, received_bytes_ = 0;
};

}  // namespace mg::server
