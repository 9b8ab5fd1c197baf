// JSON string contents from arbitrary bytes: log fields and messages carry
// whatever a client sent (labels, file names, keys), and each log line must
// still be one valid UTF-8 JSON object.
#pragma once

#include <string>
#include <string_view>

namespace mg::server {

// Appends `in` escaped for the inside of a JSON string: quotes, backslashes
// and control characters as escapes; each byte that does not start a valid
// UTF-8 sequence (overlong, surrogate, truncated, > U+10FFFF) as \ufffd.
void AppendJsonEscaped(std::string_view in, std::string* out);
std::string JsonEscaped(std::string_view in);
// The same for a text log line: one line whatever `in` holds, quotes kept.
void AppendTextEscaped(std::string_view in, std::string* out);

}  // namespace mg::server
