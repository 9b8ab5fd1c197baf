// Reading report.json back (report_json.h); report_json.cc writes it.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "core/io/registration/report_json.h"

namespace mg {

namespace {

using Json = nlohmann::json;

// A report of one entry per photo is kilobytes; the upload's cap on
// non-image files (server/upload/upload_receiver.cc) is the same.
constexpr int64_t kMaxReportBytes = 1 << 20;
// Longer than any path or reason registration writes.
constexpr size_t kMaxTextBytes = 4096;
constexpr int kFrameTags = 16;  // docs/capture-guide.md

Status Invalid(const std::string& where, const std::string& what) {
  return InvalidArgumentError(std::string(kRegistrationReportFile) + ": " +
                              where + " " + what);
}

// Printable text: shown to clients in warnings, one line each.
Status ReadText(const Json& entry, const char* key, const std::string& where,
                std::string* out) {
  const std::string at = where + "." + key;
  const auto it = entry.find(key);
  if (it == entry.end()) return Invalid(at, "is missing");
  if (!it->is_string()) return Invalid(at, "must be a string");
  const std::string& text = it->get_ref<const std::string&>();
  if (text.size() > kMaxTextBytes) {
    return Invalid(at, "is " + std::to_string(text.size()) +
                           " bytes; the limit is " +
                           std::to_string(kMaxTextBytes));
  }
  for (unsigned char c : text) {
    if (c < 0x20 || c == 0x7f) {
      return Invalid(at, "holds a control character");
    }
  }
  *out = text;
  return OkStatus();
}

// Absent: `*out` keeps its default unless `required`.
Status ReadInt(const Json& entry, const char* key, const std::string& where,
               int64_t lo, int64_t hi, bool required, int* out) {
  const std::string at = where + "." + key;
  const auto it = entry.find(key);
  if (it == entry.end()) {
    return required ? Invalid(at, "is missing") : OkStatus();
  }
  // Unsigned values above INT64_MAX would wrap in get<int64_t>.
  const bool in_range = it->is_number_unsigned()
                            ? it->get<uint64_t>() <= static_cast<uint64_t>(hi)
                            : it->is_number_integer() &&
                                  it->get<int64_t>() >= lo &&
                                  it->get<int64_t>() <= hi;
  if (!in_range) {
    return Invalid(at, "must be an integer from " + std::to_string(lo) +
                           " to " + std::to_string(hi));
  }
  *out = static_cast<int>(it->get<int64_t>());
  return OkStatus();
}

Status ReadNumber(const Json& value, const std::string& at, double* out) {
  // nlohmann parses 1e999 as infinity.
  if (!value.is_number() || !std::isfinite(value.get<double>())) {
    return Invalid(at, "must be a finite number");
  }
  *out = value.get<double>();
  return OkStatus();
}

Status ReadNumber(const Json& entry, const char* key, const std::string& where,
                  bool required, double* out) {
  const auto it = entry.find(key);
  if (it == entry.end()) {
    return required ? Invalid(where + "." + key, "is missing") : OkStatus();
  }
  return ReadNumber(*it, where + "." + key, out);
}

// camera_distance_cm, camera_pos_cm, highlight and blur_px: all or none.
Status ReadPose(const Json& entry, const std::string& where, PhotoReport* r) {
  const char* const keys[] = {"camera_distance_cm", "camera_pos_cm",
                              "highlight", "blur_px"};
  int present = 0;
  for (const char* key : keys) present += entry.contains(key) ? 1 : 0;
  if (present == 0) return OkStatus();
  MG_RETURN_IF_ERROR(ReadNumber(entry, "camera_distance_cm", where,
                                /*required=*/true, &r->camera_distance_cm));
  MG_RETURN_IF_ERROR(
      ReadNumber(entry, "blur_px", where, /*required=*/true, &r->blur_px));
  const std::string pos_at = where + ".camera_pos_cm";
  const auto pos = entry.find("camera_pos_cm");
  if (pos == entry.end()) return Invalid(pos_at, "is missing");
  if (!pos->is_array() || pos->size() != 3) {
    return Invalid(pos_at, "must be [x, y, z]");
  }
  MG_RETURN_IF_ERROR(ReadNumber((*pos)[0], pos_at + "[0]", &r->camera_x_cm));
  MG_RETURN_IF_ERROR(ReadNumber((*pos)[1], pos_at + "[1]", &r->camera_y_cm));
  MG_RETURN_IF_ERROR(ReadNumber((*pos)[2], pos_at + "[2]", &r->camera_z_cm));
  const std::string hl_at = where + ".highlight";
  const auto highlight = entry.find("highlight");
  if (highlight == entry.end()) return Invalid(hl_at, "is missing");
  if (!highlight->is_object()) return Invalid(hl_at, "must be {u, v}");
  MG_RETURN_IF_ERROR(
      ReadNumber(*highlight, "u", hl_at, /*required=*/true, &r->highlight_u));
  MG_RETURN_IF_ERROR(
      ReadNumber(*highlight, "v", hl_at, /*required=*/true, &r->highlight_v));
  r->posed = true;
  return OkStatus();
}

Status ReadPhoto(const Json& entry, const std::string& where, int photos,
                 PhotoReport* r) {
  if (!entry.is_object()) return Invalid(where, "must be an object");
  MG_RETURN_IF_ERROR(ReadText(entry, "file", where, &r->file));
  if (r->file.empty()) return Invalid(where + ".file", "is empty");
  const auto used = entry.find("used");
  if (used == entry.end() || !used->is_boolean()) {
    return Invalid(where + ".used", "must be true or false");
  }
  r->used = used->get<bool>();
  if (r->used) {
    MG_RETURN_IF_ERROR(ReadInt(entry, "index", where, 0, photos - 1,
                               /*required=*/true, &r->index));
  } else {
    MG_RETURN_IF_ERROR(ReadText(entry, "reason", where, &r->reason));
  }
  MG_RETURN_IF_ERROR(ReadInt(entry, "tags_found", where, 0, kFrameTags,
                             /*required=*/false, &r->tags_found));
  MG_RETURN_IF_ERROR(ReadNumber(entry, "reprojection_px", where,
                                /*required=*/false, &r->reprojection_px));
  return ReadPose(entry, where, r);
}

}  // namespace

StatusOr<std::vector<PhotoReport>> ParseRegistrationReport(
    std::string_view json) {
  // Ill-formed UTF-8 in strings is a parse error too.
  const Json report = Json::parse(json.begin(), json.end(), nullptr,
                                  /*allow_exceptions=*/false);
  if (report.is_discarded()) {
    return InvalidArgumentError(std::string(kRegistrationReportFile) +
                                " is not valid JSON (UTF-8)");
  }
  if (!report.is_object()) return Invalid("the report", "must be an object");
  const auto photos = report.find("photos");
  if (photos == report.end() || !photos->is_array()) {
    return Invalid("photos", "must be an array of photo entries");
  }
  const int n = static_cast<int>(std::min<size_t>(
      photos->size(), static_cast<size_t>(std::numeric_limits<int>::max())));
  std::vector<PhotoReport> reports(n);
  std::vector<bool> index_taken(n, false);
  int used = 0;
  for (int i = 0; i < n; ++i) {
    const std::string where = "photos[" + std::to_string(i) + "]";
    MG_RETURN_IF_ERROR(ReadPhoto((*photos)[i], where, n, &reports[i]));
    if (!reports[i].used) continue;
    ++used;
    if (index_taken[reports[i].index]) {
      return Invalid(where + ".index",
                     std::to_string(reports[i].index) + " is used twice");
    }
    index_taken[reports[i].index] = true;
  }
  // Used photos are the capture's views 0..used-1 (NN.png).
  for (int i = 0; i < used; ++i) {
    if (!index_taken[i]) {
      return Invalid("photos", "give no used photo index " + std::to_string(i) +
                                   " (indices must be 0.." +
                                   std::to_string(used - 1) + ")");
    }
  }
  return reports;
}

StatusOr<std::vector<PhotoReport>> ReadCaptureRegistrationReport(
    const std::string& dir, int64_t views) {
  const std::filesystem::path path =
      std::filesystem::path(dir) / kRegistrationReportFile;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return std::vector<PhotoReport>();
  const auto bytes = std::filesystem::file_size(path, ec);
  if (ec) return Invalid("the file", "cannot be read: " + ec.message());
  if (bytes > static_cast<uint64_t>(kMaxReportBytes)) {
    return Invalid("the file", "is " + std::to_string(bytes) +
                                   " bytes; the limit is " +
                                   std::to_string(kMaxReportBytes));
  }
  std::ifstream in(path, std::ios::binary);
  std::string text(bytes, '\0');
  if (!in.read(text.data(), static_cast<std::streamsize>(text.size()))) {
    return Invalid("the file", "cannot be read");
  }
  MG_ASSIGN_OR_RETURN(std::vector<PhotoReport> reports,
                      ParseRegistrationReport(text));
  int64_t used = 0;
  for (const PhotoReport& r : reports) used += r.used ? 1 : 0;
  if (used != views) {
    return Invalid("photos", "lists " + std::to_string(used) +
                                 " used photos; the capture has " +
                                 std::to_string(views));
  }
  return reports;
}

}  // namespace mg
