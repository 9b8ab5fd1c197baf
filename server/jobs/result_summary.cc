#include "server/jobs/result_summary.h"

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

namespace mg::server {

namespace fs = std::filesystem;

std::vector<std::string> DroppedPhotoWarnings(
    const std::vector<PhotoReport>& reports) {
  std::vector<std::string> warnings;
  int dropped = 0;
  for (const PhotoReport& r : reports) {
    if (r.used) continue;
    if (++dropped > kMaxDroppedPhotoWarnings) continue;
    std::string warning = "photo " + fs::path(r.file).filename().string() +
                          " dropped by registration: " +
                          (r.reason.empty() ? "no reason given" : r.reason);
    // A cut inside a UTF-8 sequence becomes U+FFFD (AnnotateSummary).
    if (warning.size() > kMaxWarningBytes) {
      warning = warning.substr(0, kMaxWarningBytes) + "...";
    }
    warnings.push_back(std::move(warning));
  }
  if (dropped > kMaxDroppedPhotoWarnings) {
    warnings.push_back(std::to_string(dropped - kMaxDroppedPhotoWarnings) +
                       " more photos dropped by registration (" +
                       std::to_string(dropped) +
                       " in all; report.json lists each)");
  }
  return warnings;
}

std::string AnnotateSummary(const std::string& summary_json,
                            const std::string& output_dir,
                            const std::vector<std::string>& warnings) {
  nlohmann::json summary =
      nlohmann::json::parse(summary_json, nullptr, /*allow_exceptions=*/false);
  if (!summary.is_object()) return summary_json;
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(output_dir, ec)) {
    files.push_back(entry.path().filename().string() +
                    (entry.is_directory(ec) ? "/" : ""));
  }
  std::sort(files.begin(), files.end());
  summary["files"] = files;
  if (!warnings.empty()) summary["warnings"] = warnings;
  // Replacement characters where a file name is not UTF-8: never throws.
  return summary.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace mg::server
