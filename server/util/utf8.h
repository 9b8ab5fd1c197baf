// UTF-8 well-formedness for text that clients send (labels, keys, names).
#pragma once

#include <string_view>

namespace mg::server {

// True when `s` is well-formed UTF-8 (no overlong forms, no surrogates,
// nothing above U+10FFFF).
bool IsValidUtf8(std::string_view s);

// True when `s` holds a C0 control character or DEL (newlines, escapes):
// text shown in listings and logs stays on one line.
bool HasControlCharacter(std::string_view s);

}  // namespace mg::server
