#include "server/jobs/result_summary.h"

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

namespace mg::server {

namespace fs = std::filesystem;

std::vector<std::string> DroppedPhotoWarnings(
    const std::vector<PhotoReport>& reports) {
  std::vector<std::string> warnings;
  for (const PhotoReport& r : reports) {
    if (r.used) continue;
    warnings.push_back("photo " + fs::path(r.file).filename().string() +
                       " dropped by registration: " +
                       (r.reason.empty() ? "no reason given" : r.reason));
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
