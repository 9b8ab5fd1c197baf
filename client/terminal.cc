#include "client/terminal.h"

#include <sys/ioctl.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <cstring>

namespace mg::client {

namespace {

constexpr int kDefaultColumns = 80;

// Set by SIGWINCH (and at start): the cached widths are stale.
std::atomic<bool> g_resized{true};
std::atomic<int> g_columns[3];  // per standard descriptor

void OnWindowChange(int) { g_resized = true; }

int ReadColumns(int fd) {
  winsize size{};
  if (ioctl(fd, TIOCGWINSZ, &size) == 0 && size.ws_col > 0) return size.ws_col;
  const char* env = std::getenv("COLUMNS");
  const int columns = env ? std::atoi(env) : 0;
  return columns > 0 ? columns : kDefaultColumns;
}

}  // namespace

TerminalStyle StyleFor(bool is_terminal, const char* term,
                       const char* no_color) {
  TerminalStyle style;
  style.redraw = is_terminal && term && *term && std::strcmp(term, "dumb") != 0;
  style.colour = style.redraw && !(no_color && *no_color);
  return style;
}

TerminalStyle StyleOf(int fd) {
  return StyleFor(isatty(fd) == 1, std::getenv("TERM"),
                  std::getenv("NO_COLOR"));
}

int TerminalColumns(int fd) {
  if (fd < 0 || fd > 2) return ReadColumns(fd);
  if (g_resized.exchange(false)) {
    for (int i = 0; i < 3; ++i) g_columns[i] = ReadColumns(i);
  }
  return g_columns[fd];
}

void WatchWindowSize() {
  struct sigaction action {};
  action.sa_handler = OnWindowChange;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  sigaction(SIGWINCH, &action, nullptr);
}

std::string Coloured(const std::string& text, const char* sgr, bool colour) {
  if (!colour) return text;
  return std::string("\033[") + sgr + "m" + text + "\033[0m";
}

}  // namespace mg::client
