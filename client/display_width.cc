#include "client/display_width.h"

#include <algorithm>
#include <clocale>
#include <cstring>
#include <cwchar>
#include <sstream>

namespace mg::client {

namespace {

constexpr char kEllipsis[] = "...";
constexpr size_t kEllipsisColumns = sizeof(kEllipsis) - 1;
constexpr size_t kContinuationIndent = 2;
// Narrower "terminals" are left alone: no line could hold a key and value.
constexpr int kMinWrapColumns = 20;

// The character starting at `s[i]`: its code point and byte length. A byte
// that starts no valid sequence is one character of its own (code point
// -1); an ANSI CSI sequence (ESC [ ... final byte) is one of no width
// (code point 0).
struct Character {
  long code_point;
  size_t bytes;
};

Character Decode(const std::string& s, size_t i) {
  const unsigned char lead = static_cast<unsigned char>(s[i]);
  if (lead == 0x1B && i + 1 < s.size() && s[i + 1] == '[') {
    size_t end = i + 2;
    while (end < s.size() && !(s[end] >= 0x40 && s[end] <= 0x7E)) ++end;
    return {0, std::min(end + 1, s.size()) - i};
  }
  const size_t bytes = lead < 0x80           ? 1
                       : (lead >> 5) == 0x6  ? 2
                       : (lead >> 4) == 0xE  ? 3
                       : (lead >> 3) == 0x1E ? 4
                                             : 0;
  if (bytes == 0 || i + bytes > s.size()) return {-1, 1};
  if (bytes == 1) return {lead, 1};
  long cp = lead & (0x7F >> bytes);
  for (size_t k = 1; k < bytes; ++k) {
    const unsigned char next = static_cast<unsigned char>(s[i + k]);
    if ((next & 0xC0) != 0x80) return {-1, 1};
    cp = (cp << 6) | (next & 0x3F);
  }
  return {cp, bytes};
}

size_t Columns(long code_point) {
  if (code_point < 0) return 1;
  if (code_point == 0) return 0;
  const int w = wcwidth(static_cast<wchar_t>(code_point));
  return w < 0 ? 1 : static_cast<size_t>(w);
}

// The longest start of `s` (from byte `from`) within `columns` columns:
// its end in bytes.
size_t TakeColumns(const std::string& s, size_t from, size_t columns) {
  size_t used = 0, end = from;
  while (end < s.size()) {
    const Character c = Decode(s, end);
    const size_t w = Columns(c.code_point);
    if (used + w > columns) break;
    used += w;
    end += c.bytes;
  }
  return end;
}

bool IsUtf8(const char* locale) {
  return locale &&
         (std::strstr(locale, "UTF-8") || std::strstr(locale, "utf8"));
}

// Where a "  key:   value" line's value starts; 0 when it has no key.
size_t ValueColumn(const std::string& line) {
  const size_t colon = line.find(": ");
  if (colon == std::string::npos) return 0;
  const size_t value = line.find_first_not_of(' ', colon + 1);
  return value == std::string::npos ? 0 : value;
}

std::string WrapLine(const std::string& line, size_t limit) {
  if (DisplayWidth(line) <= limit) return line;
  size_t value = ValueColumn(line);
  if (DisplayWidth(line.substr(0, value)) > limit / 2) value = 0;
  const size_t indent =
      value > 0 ? DisplayWidth(line.substr(0, value)) : kContinuationIndent;
  const std::string margin(indent, ' ');
  std::string out = line.substr(0, value);
  size_t used = DisplayWidth(out);
  bool line_empty = true;  // no word on the current line yet
  std::istringstream words(line.substr(value));
  std::string word;
  while (words >> word) {
    if (!line_empty && used + 1 + DisplayWidth(word) > limit) {
      out += "\n" + margin;
      used = indent;
    } else if (!line_empty) {
      out += ' ';
      ++used;
    }
    // A word wider than the rest of the line is cut where the line ends.
    size_t from = 0;
    while (DisplayWidth(word.substr(from)) > limit - used) {
      const size_t end = TakeColumns(word, from, limit - used);
      out += word.substr(from, end - from) + "\n" + margin;
      used = indent;
      from = end;
    }
    out += word.substr(from);
    used += DisplayWidth(word.substr(from));
    line_empty = false;
  }
  return out;
}

}  // namespace

void UseUtf8CharacterWidths() {
  if (IsUtf8(std::setlocale(LC_CTYPE, ""))) return;
  std::setlocale(LC_CTYPE, "C.UTF-8");
}

size_t DisplayWidth(const std::string& utf8) {
  size_t columns = 0;
  for (size_t i = 0; i < utf8.size();) {
    const Character c = Decode(utf8, i);
    columns += Columns(c.code_point);
    i += c.bytes;
  }
  return columns;
}

std::string ClipToWidth(const std::string& utf8, size_t columns) {
  if (DisplayWidth(utf8) <= columns) return utf8;
  if (columns <= kEllipsisColumns)
    return utf8.substr(0, TakeColumns(utf8, 0, columns));
  return utf8.substr(0, TakeColumns(utf8, 0, columns - kEllipsisColumns)) +
         kEllipsis;
}

std::string WrapToWidth(const std::string& text, int columns) {
  if (columns < kMinWrapColumns) return text;
  const size_t limit = static_cast<size_t>(columns - 1);
  std::string out, line;
  std::istringstream lines(text);
  while (std::getline(lines, line)) {
    out += WrapLine(line, limit);
    if (!lines.eof()) out += "\n";
  }
  return out;
}

}  // namespace mg::client
