// report.json as a client may upload it beside a registered capture
// (core/io/registration/report_json.h). Besides ASan/UBSan, an accepted
// report must hold what the server relies on: used photos numbered
// 0..n-1 once each, short single-line text.
#include <cstdint>
#include <string_view>
#include <vector>

#include "core/io/registration/report_json.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto reports = mg::ParseRegistrationReport(
      std::string_view(reinterpret_cast<const char*>(data), size));
  if (!reports.ok()) return 0;
  std::vector<bool> seen(reports->size(), false);
  size_t used = 0;
  for (const mg::PhotoReport& r : *reports) {
    for (const std::string* text : {&r.file, &r.reason}) {
      if (text->size() > 4096) __builtin_trap();
      for (unsigned char c : *text) {
        if (c < 0x20 || c == 0x7f) __builtin_trap();
      }
    }
    if (r.file.empty()) __builtin_trap();
    if (!r.used) continue;
    ++used;
    if (r.index < 0 || static_cast<size_t>(r.index) >= seen.size() ||
        seen[r.index]) {
      __builtin_trap();
    }
    seen[r.index] = true;
  }
  for (size_t i = 0; i < used; ++i) {
    if (!seen[i]) __builtin_trap();
  }
  return 0;
}
