// The summary a finished job reports: the engine's summary plus what the
// server knows of the run, so clients can show it without reading files.
#pragma once

#include <string>
#include <vector>

#include "core/io/registration/register.h"

namespace mg::server {

// A summary rides in every Job reply and ListJobs page, so what grows
// with the input is capped: the first kMaxDroppedPhotoWarnings dropped
// photos get a warning each, cut to kMaxWarningBytes.
inline constexpr int kMaxDroppedPhotoWarnings = 16;
inline constexpr size_t kMaxWarningBytes = 256;

// One warning per photo that registration dropped, with its reason, up to
// the cap; then one warning counting the rest.
std::vector<std::string> DroppedPhotoWarnings(
    const std::vector<PhotoReport>& reports);

// `summary_json` with "files" (the output folder's entries, sorted; folders
// end in "/") and, when any, "warnings" appended. Unparsable input is
// returned unchanged.
std::string AnnotateSummary(const std::string& summary_json,
                            const std::string& output_dir,
                            const std::vector<std::string>& warnings);

}  // namespace mg::server
