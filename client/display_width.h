// Terminal columns of UTF-8 text: East Asian wide characters and emoji take
// two, combining marks none (wcwidth), so tables and bars line up.
#pragma once

#include <cstddef>
#include <string>

namespace mg::client {

// Makes wcwidth read UTF-8 widths: the user's locale when it is UTF-8,
// else C.UTF-8 (labels come from the server as UTF-8 whatever the locale).
// Character classes only: numbers and messages keep the "C" formats.
void UseUtf8CharacterWidths();

// Columns `utf8` takes on a terminal. ANSI escape sequences (colours)
// take none; a byte that is not UTF-8 and a character wcwidth does not
// know take one each.
size_t DisplayWidth(const std::string& utf8);

// `utf8` cut to at most `columns` columns without splitting a character,
// ending in "..." when cut (when `columns` leaves room for it).
std::string ClipToWidth(const std::string& utf8, size_t columns);

// Each line of `text` wider than `columns` - 1 (the last column would wrap
// on some terminals) broken at spaces; continuation lines start where the
// line's value does ("key:" and its padding) or two columns in. Lines are
// kept whole when `columns` <= 0 (not a terminal).
std::string WrapToWidth(const std::string& text, int columns);

}  // namespace mg::client
