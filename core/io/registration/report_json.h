// report.json, the registration report (docs/capture-guide.md §6): written
// by registration (mgregister puts it beside the capture it registers, the
// server into a raw-photo job's results) and read back from a registered
// capture that carries one, for the photos registration dropped.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/engine/status.h"
#include "core/io/registration/register.h"

namespace mg {

inline constexpr char kRegistrationReportFile[] = "report.json";

// options, camera, resolution and one entry per input photo (file, used,
// reason | index, tags_found, reprojection_px, ...).
std::string RegistrationReportJson(const RegistrationResult& result,
                                   const RegistrationOptions& options);

// The photo entries of a report, in its order. INVALID_ARGUMENT naming the
// entry and field for anything but a JSON object whose "photos" is an array
// of entries as RegistrationReportJson writes them: file (printable UTF-8),
// used, index (used photos: 0..n-1, each once) or reason (dropped ones),
// tags_found, reprojection_px and, when posed, camera and highlight fields.
StatusOr<std::vector<PhotoReport>> ParseRegistrationReport(
    std::string_view json);

// DIR/report.json of a registered capture with `views` photos: no entries
// when the folder has none; otherwise parsed and checked to list exactly
// `views` used photos (INVALID_ARGUMENT naming the file).
StatusOr<std::vector<PhotoReport>> ReadCaptureRegistrationReport(
    const std::string& dir, int64_t views);

}  // namespace mg
