#include "server/util/json_escape.h"

#include <cstdio>

namespace mg::server {

namespace {

// Length of the valid UTF-8 sequence starting at in[i], or 0 (RFC 3629).
size_t Utf8SequenceLength(std::string_view in, size_t i) {
  const auto byte = [&in](size_t k) {
    return static_cast<unsigned char>(in[k]);
  };
  const unsigned char b0 = byte(i);
  size_t n = 0;
  unsigned char lo = 0x80, hi = 0xBF;  // allowed range of the second byte
  if (b0 >= 0xC2 && b0 <= 0xDF) {
    n = 2;
  } else if (b0 >= 0xE0 && b0 <= 0xEF) {
    n = 3;
    if (b0 == 0xE0) lo = 0xA0;  // overlong
    if (b0 == 0xED) hi = 0x9F;  // surrogates
  } else if (b0 >= 0xF0 && b0 <= 0xF4) {
    n = 4;
    if (b0 == 0xF0) lo = 0x90;  // overlong
    if (b0 == 0xF4) hi = 0x8F;  // above U+10FFFF
  } else {
    return 0;
  }
  if (i + n > in.size()) return 0;
  if (byte(i + 1) < lo || byte(i + 1) > hi) return 0;
  for (size_t k = 2; k < n; ++k) {
    if (byte(i + k) < 0x80 || byte(i + k) > 0xBF) return 0;
  }
  return n;
}

// quote: whether '"' is escaped (JSON) or kept (text lines).
void AppendEscaped(std::string_view in, bool quote, std::string* out) {
  for (size_t i = 0; i < in.size();) {
    const unsigned char c = static_cast<unsigned char>(in[i]);
    if (c >= 0x80) {
      const size_t n = Utf8SequenceLength(in, i);
      if (n == 0) {
        out->append("\\ufffd");
        ++i;
      } else {
        out->append(in.substr(i, n));
        i += n;
      }
      continue;
    }
    switch (c) {
      case '"':
        out->append(quote ? "\\\"" : "\"");
        break;
      case '\\':
        out->append("\\\\");
        break;
      case '\n':
        out->append("\\n");
        break;
      case '\r':
        out->append("\\r");
        break;
      case '\t':
        out->append("\\t");
        break;
      default:
        if (c < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof(buf), "\\u%04x", c);
          out->append(buf);
        } else {
          out->push_back(static_cast<char>(c));
        }
    }
    ++i;
  }
}

}  // namespace

void AppendJsonEscaped(std::string_view in, std::string* out) {
  AppendEscaped(in, /*quote=*/true, out);
}

void AppendTextEscaped(std::string_view in, std::string* out) {
  AppendEscaped(in, /*quote=*/false, out);
}

std::string JsonEscaped(std::string_view in) {
  std::string out;
  AppendJsonEscaped(in, &out);
  return out;
}

}  // namespace mg::server
