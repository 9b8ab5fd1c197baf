#include "server/upload/upload_receiver.h"

#include <algorithm>
#include <limits>
#include <set>

#include "core/io/capture_io.h"
#include "core/io/registration/report_json.h"
#include "server/upload/image_header.h"
#include "server/util/error_reason.h"
#include "server/util/files.h"
#include "server/util/utf8.h"

namespace mg::server {

const char* const kCalibrationFiles[4] = {"camera_pos.txt", "light_pos.txt",
                                          "image_size.txt", "light_power.txt"};

namespace {
bool IsCalibration(const std::string& name) {
  return std::find(std::begin(kCalibrationFiles), std::end(kCalibrationFiles),
                   name) != std::end(kCalibrationFiles);
}
// The text files of a registered capture: calibration and, from
// mgregister, the registration report.
bool IsCaptureText(const std::string& name) {
  return IsCalibration(name) || name == kRegistrationReportFile;
}
constexpr int64_t kMaxCalibrationBytes = 1 << 20;
// Twice this still fits in int64_t, so the saturating sum cannot wrap.
constexpr int64_t kMaxDeclaredBytes = int64_t{1} << 61;
constexpr int64_t kMaxInt64 = std::numeric_limits<int64_t>::max();

// A free-text field: at most `max` bytes of UTF-8 on one line.
Status CheckText(const char* field, const std::string& value, int max) {
  if (static_cast<int64_t>(value.size()) > max) {
    return FieldError(field, std::string(field) + " is " +
                                 std::to_string(value.size()) +
                                 " bytes; the limit is " + std::to_string(max));
  }
  if (!IsValidUtf8(value)) {
    return FieldError(field, std::string(field) + " is not valid UTF-8");
  }
  if (HasControlCharacter(value)) {
    return FieldError(field, std::string(field) +
                                 " holds a control character (newline, tab, "
                                 "escape...)");
  }
  return OkStatus();
}

// A file name as the header lists it; `n` may hold anything a client sent,
// so messages quote it only once it is known to be short, printable text.
Status CheckFileName(const std::string& n) {
  if (n.size() > static_cast<size_t>(kMaxFileNameBytes) || !IsValidUtf8(n) ||
      HasControlCharacter(n)) {
    return FieldError(
        "files[].name",
        "files[].name: a name of " + std::to_string(n.size()) +
            " bytes is not a short, printable UTF-8 file name (at most " +
            std::to_string(kMaxFileNameBytes) + " bytes)");
  }
  if (!IsPlainFileName(n)) {
    return FieldError("files[].name", "file name '" + n +
                                          "' must be a plain name without "
                                          "folders");
  }
  return OkStatus();
}

// Photos of a registered capture are named by view: 00.png, 01.png, ...
Status CheckPhotoName(const std::string& n) {
  StatusOr<std::optional<int>> index = PhotoViewIndex(n);
  if (!index.ok()) return WithReason(index.status(), Reason::kInvalidCapture);
  if (!*index) {
    return Refusal(
        Reason::kInvalidCapture,
        "photo " + n +
            ": a registered capture names its photos by view number (00.png, "
            "01.png, ...) to match the rows of camera_pos.txt");
  }
  return OkStatus();
}

// An uploaded photo's size, or INVALID_CAPTURE when it does not decode.
StatusOr<ImageDims> ImageDimsOf(const std::string& path) {
  StatusOr<ImageDims> dims = ReadImageDims(path);
  if (!dims.ok()) return WithReason(dims.status(), Reason::kInvalidCapture);
  return dims;
}

}  // namespace

UploadReceiver::UploadReceiver(const pb::SubmitHeader& header,
                               std::string staging_dir,
                               const UploadLimits& limits)
    : header_(header), dir_(std::move(staging_dir)), limits_(limits) {
  for (const pb::FileInfo& f : header_.files()) {
    if (HasImageExtension(f.name())) ++num_images_;
    // Saturating: sizes are whatever a client declared.
    declared_bytes_ = std::min(
        kMaxDeclaredBytes,
        declared_bytes_ + std::clamp<int64_t>(f.size(), 0, kMaxDeclaredBytes));
    files_[f.name()].declared = f.size();
  }
}

Status UploadReceiver::CheckHeader() const {
  const bool raw = header_.has_raw_photos();
  MG_RETURN_IF_ERROR(
      CheckText("label", header_.label(), limits_.max_label_bytes));
  MG_RETURN_IF_ERROR(CheckText("idempotency_key", header_.idempotency_key(),
                               limits_.max_idempotency_key_bytes));
  // Counted before the per-file checks, so a header of a million names is
  // refused without walking them.
  if (num_images_ > limits_.max_images) {
    return Refusal(
        Reason::kTooManyImages,
        std::to_string(num_images_) + " images exceed the server's limit of " +
            std::to_string(limits_.max_images) + " per job (--max-images)",
        LimitMetadata("--max-images", limits_.max_images, num_images_));
  }
  if (header_.files_size() > limits_.max_images + 5) {
    return InvalidArgumentError(std::to_string(header_.files_size()) +
                                " files listed: a capture is at most " +
                                std::to_string(limits_.max_images) +
                                " photos (--max-images), 4 calibration "
                                "files and report.json");
  }
  std::set<std::string> seen;
  for (const pb::FileInfo& f : header_.files()) {
    const std::string& n = f.name();
    MG_RETURN_IF_ERROR(CheckFileName(n));
    if (!seen.insert(n).second) {
      return InvalidArgumentError("file " + n + " is listed twice");
    }
    if (f.size() <= 0) {
      return InvalidArgumentError("file " + n + " is empty (size " +
                                  std::to_string(f.size()) + ")");
    }
    bool image = HasImageExtension(n);
    if (!image && (raw || !IsCaptureText(n))) {
      return Refusal(
          Reason::kInvalidCapture,
          "file " + n + " is not accepted: send PNG/JPEG photos" +
              (raw ? std::string()
                   : " and the calibration files camera_pos.txt, "
                     "light_pos.txt, image_size.txt, "
                     "light_power.txt (and mgregister's report.json)"));
    }
    if (!image && f.size() > kMaxCalibrationBytes) {
      return Refusal(Reason::kFileTooLarge,
                     "file " + n + " is too large (" +
                         std::to_string(f.size()) +
                         " bytes; text files are at most " +
                         std::to_string(kMaxCalibrationBytes) + ")",
                     {{"file", n},
                      {"limit_value", std::to_string(kMaxCalibrationBytes)},
                      {"value", std::to_string(f.size())}});
    }
    if (image && !raw) MG_RETURN_IF_ERROR(CheckPhotoName(n));
  }
  if (num_images_ == 0) {
    return Refusal(Reason::kInvalidCapture,
                   "the capture has no images (PNG or JPEG)");
  }
  if (declared_bytes_ > limits_.max_bytes) {
    return Refusal(Reason::kUploadTooLarge,
                   "upload of " + std::to_string(declared_bytes_) +
                       " bytes exceeds the server's limit of " +
                       std::to_string(limits_.max_bytes) +
                       " bytes per job (--max-upload-bytes); downscale or "
                       "send fewer photos",
                   LimitMetadata("--max-upload-bytes", limits_.max_bytes,
                                 declared_bytes_));
  }
  if (!raw) {
    // All four, as LoadLighting reads them when the job runs.
    for (const char* name : kCalibrationFiles) {
      if (!seen.count(name)) {
        return Refusal(
            Reason::kInvalidCapture,
            std::string("missing calibration file ") + name +
                ": a registered capture needs camera_pos.txt, light_pos.txt, "
                "image_size.txt and light_power.txt (or send raw photos with a "
                "frame size)");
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
    // Declared names are short; this one may be megabytes.
    const std::string shown =
        chunk.name().size() <= static_cast<size_t>(kMaxFileNameBytes)
            ? chunk.name()
            : chunk.name().substr(0, 64) + "...";
    return InvalidArgumentError("chunk for undeclared file '" + shown +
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
    MG_ASSIGN_OR_RETURN(ImageDims d, ImageDimsOf(dir_ + "/" + name));
    // Divided, not multiplied: a header may claim 2^32 x 2^32.
    if (d.width > limits_.max_pixels / d.height) {
      const int64_t pixels =
          d.width > kMaxInt64 / d.height ? kMaxInt64 : d.width * d.height;
      ErrorMetadata metadata =
          LimitMetadata("--max-pixels", limits_.max_pixels, pixels);
      metadata.emplace_back("file", name);
      return Refusal(Reason::kPixelsTooMany,
                     "image " + name + " has " + std::to_string(d.width) + "x" +
                         std::to_string(d.height) +
                         " pixels, over the server's limit of " +
                         std::to_string(limits_.max_pixels) + " (--max-pixels)",
                     std::move(metadata));
    }
    if (first_name.empty()) {
      first = d;
      first_name = name;
    } else if (!header_.has_raw_photos() &&
               (d.width != first.width || d.height != first.height)) {
      return Refusal(
          Reason::kInvalidCapture,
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
