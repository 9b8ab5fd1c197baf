// spdlog set-up: human-readable lines, or one JSON object per line.
#pragma once

namespace mg::server {

void SetupLogging(bool json);

}  // namespace mg::server
