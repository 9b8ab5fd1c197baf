// The cost of registration, which mgrecon skips for a folder that already
// holds a registered capture (IsRegisteredCapture): synthetic hand-held
// photos of the frame, registered once (I/O builds only).
#pragma once

#include <string>

#include "core/engine/status.h"

namespace mg::bench {

// JSON object {"skip":"registration", ...} with the seconds registration
// took for 7 photos of 1200x900 and whether the written result is then
// recognised as registered (so the skip applies).
StatusOr<std::string> MeasureRegistration(const std::string& work_dir);

}  // namespace mg::bench
