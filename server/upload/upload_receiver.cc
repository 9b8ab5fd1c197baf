#include "server/upload/upload_receiver.h"

#include <algorithm>
#include <set>

#include "server/upload/image_header.h"
#include "server/util/files.h"

namespace mg::server {

const char* const kCalibrationFiles[4] = {"camera_pos.txt", "light_pos.txt",
                                          "image_size.txt", "light_power.txt"};

namespace {
bool IsCalibration(const std::string& name) {
  return std::find(std::begin(kCalibrationFiles), std::end(kCalibrationFiles),
                   name) != std::end(kCalibrationFiles);
}
constexpr int64_t kMaxCalibrationBytes = 1 << 20;
}  // namespace

UploadReceiver::UploadReceiver(const pb::SubmitHeader& header,
                               std::string staging_dir,
                               const UploadLimits& limits)
    : header_(header), dir_(std::move(staging_dir)), limits_(limits) {
  for (const pb::FileInfo& f : header_.files()) {
    if (HasImageExtension(f.name())) ++num_images_;
    declared_bytes_ += std::max<int64_t>(0, f.size());
    files_[f.name()].declared = f.size();
  }
}

Status UploadReceiver::CheckHeader() const {
  const bool raw = header_.has_raw_photos();
  std::set<std::string> seen;
  for (const pb::FileInfo& f : header_.files()) {
    const std::string& n = f.name();
    if (!IsPlainFileName(n)) {
      return InvalidArgumentError("file name '" + n +
                                  "' must be a plain name without folders");
    }
    if (!seen.insert(n).second) {
      return InvalidArgumentError("file " + n + " is listed twice");
    }
    if (f.size() <= 0) {
      return InvalidArgumentError("file " + n + " is empty (size " +
                                  std::to_string(f.size()) + ")");
    }
    bool image = HasImageExtension(n);
    if (!image && (raw || !IsCalibration(n))) {
      return InvalidArgumentError(
          "file " + n + " is not accepted: send PNG/JPEG photos" +
          (raw ? std::string()
               : " and the calibration files camera_pos.txt, "
                 "light_pos.txt, image_size.txt, "
                 "light_power.txt"));
    }
    if (!image && f.size() > kMaxCalibrationBytes) {
      return InvalidArgumentError("calibration file " + n + " is too large");
    }
  }
  if (num_images_ == 0) {
    return InvalidArgumentError("the capture has no images (PNG or JPEG)");
  }
  if (num_images_ > limits_.max_images) {
    return InvalidArgumentError(
        std::to_string(num_images_) + " images exceed the server's limit of " +
        std::to_string(limits_.max_images) + " per job (--max-images)");
  }
  if (declared_bytes_ > limits_.max_bytes) {
    return ResourceExhaustedError(
        "upload of " + std::to_string(declared_bytes_) +
        " bytes exceeds the server's limit of " +
        std::to_string(limits_.max_bytes) +
        " bytes per job (--max-upload-bytes); downscale or send fewer photos");
  }
  if (raw) {
    if (!(header_.raw_photos().frame_size_cm() > 0)) {
      return InvalidArgumentError(
          "raw photos need raw_photos.frame_size_cm > 0 (the measured outer "
          "extent of the marker ring)");
    }
    if (!(header_.raw_photos().frame_depth_cm() >= 0)) {
      return InvalidArgumentError("raw_photos.frame_depth_cm must be >= 0");
    }
  } else {
    for (int i = 0; i < 3; ++i) {  // light_power.txt may be defaulted
      if (!seen.count(kCalibrationFiles[i])) {
        return InvalidArgumentError(
            std::string("missing calibration file ") + kCalibrationFiles[i] +
            ": a registered capture needs camera_pos.txt, light_pos.txt and "
            "image_size.txt (or send raw photos with a frame size)");
      }
    }
  }
  return OkStatus();
}

Status UploadReceiver::Open() {
  RemoveTree(dir_);
  return MakeDirs(dir_);
}

Status UploadReceiver::Write(const pb::FileChunk& chunk) {
  auto it = files_.find(chunk.name());
  if (it == files_.end()) {
    return InvalidArgumentError("chunk for undeclared file '" + chunk.name() +
                                "'; list every file in the header");
  }
  File& f = it->second;
  if (chunk.offset() != f.received) {
    return InvalidArgumentError("file " + chunk.name() + ": chunk at offset " +
                                std::to_string(chunk.offset()) + ", expected " +
                                std::to_string(f.received));
  }
  int64_t n = static_cast<int64_t>(chunk.data().size());
  if (f.received + n > f.declared) {
    return InvalidArgumentError("file " + chunk.name() +
                                " is larger than its "
                                "declared " +
                                std::to_string(f.declared) + " bytes");
  }
  if (!f.out) {
    f.out = std::make_unique<std::ofstream>(dir_ + "/" + chunk.name(),
                                            std::ios::binary | std::ios::trunc);
    f.hash = std::make_unique<Sha256>();
  }
  f.out->write(chunk.data().data(), n);
  if (!*f.out) {
    return InternalError("cannot store " + chunk.name() + " (disk full?)");
  }
  f.hash->Update(chunk.data().data(), chunk.data().size());
  f.received += n;
  received_bytes_ += n;
  return OkStatus();
}

Status UploadReceiver::Finish() {
  ImageDims first;
  std::string first_name;
  for (auto& [name, f] : files_) {
    if (f.received != f.declared) {
      return InvalidArgumentError("file " + name + " ended after " +
                                  std::to_string(f.received) + " of " +
                                  std::to_string(f.declared) + " bytes");
    }
    f.out->close();
    if (!*f.out) return InternalError("cannot store " + name);
    MG_RETURN_IF_ERROR(SyncPath(dir_ + "/" + name));
    f.digest = f.hash->HexDigest();
    if (!HasImageExtension(name)) continue;
    MG_ASSIGN_OR_RETURN(ImageDims d, ReadImageDims(dir_ + "/" + name));
    if (d.width * d.height > limits_.max_pixels) {
      return InvalidArgumentError(
          "image " + name + " has " + std::to_string(d.width) + "x" +
          std::to_string(d.height) + " pixels, over the server's limit of " +
          std::to_string(limits_.max_pixels) + " (--max-pixels)");
    }
    if (first_name.empty()) {
      first = d;
      first_name = name;
    } else if (!header_.has_raw_photos() &&
               (d.width != first.width || d.height != first.height)) {
      return InvalidArgumentError(
          "image " + name + " is " + std::to_string(d.width) + "x" +
          std::to_string(d.height) + " but " + first_name + " is " +
          std::to_string(first.width) + "x" + std::to_string(first.height) +
          ": all photos of a registered capture must have the same size");
    }
  }
  return SyncPath(dir_);
}

std::string UploadReceiver::ContentHash() const {
  Sha256 h;
  for (const auto& [name, f] : files_) {  // std::map: sorted by name
    h.Update(name);
    h.Update("\0", 1);
    h.Update(f.digest);
  }
  return h.HexDigest();
}

}  // namespace mg::server
