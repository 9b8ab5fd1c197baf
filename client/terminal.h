// What a person's terminal can show: whether progress is redrawn in place
// and coloured, and how many columns it has (re-read after SIGWINCH).
#pragma once

#include <string>

namespace mg::client {

struct TerminalStyle {
  bool redraw = false;  // one line rewritten in place (a bar, a meter)
  bool colour = false;  // ANSI colours
};

// A terminal with a TERM other than "dumb" redraws; it also gets colour
// unless NO_COLOR is set (https://no-color.org). Anything else gets plain
// lines. `term` and `no_color` are the variables' values (null: unset).
TerminalStyle StyleFor(bool is_terminal, const char* term,
                       const char* no_color);
// StyleFor file descriptor `fd` and this process's environment.
TerminalStyle StyleOf(int fd);

// Columns of the terminal on `fd` (TIOCGWINSZ), else $COLUMNS, else 80.
// Cached until the window changes size (SIGWINCH, see WatchWindowSize).
int TerminalColumns(int fd);
// Installs the SIGWINCH handler that makes TerminalColumns read again.
void WatchWindowSize();

// ANSI colours (SGR parameters) mgclient uses.
inline constexpr char kRed[] = "31", kGreen[] = "32", kYellow[] = "33";

// `text` in ANSI colour `sgr` (e.g. kGreen) when `colour`, else as is.
std::string Coloured(const std::string& text, const char* sgr, bool colour);

}  // namespace mg::client
