// Terminal-aware output without a terminal: display widths (wcwidth), the
// progress bar fitted to 12-200 columns, line wrapping, the job table with
// wide characters, when to redraw and colour, and the width of a
// pseudo-terminal read again after SIGWINCH.
#include <gtest/gtest.h>
#include <pty.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <clocale>
#include <csignal>
#include <sstream>

#include "client/display_width.h"
#include "client/job_format.h"
#include "client/progress_line.h"
#include "client/terminal.h"

namespace mg::client {
namespace {

class Utf8Widths : public ::testing::Test {
 protected:
  void SetUp() override { UseUtf8CharacterWidths(); }
  void TearDown() override { std::setlocale(LC_CTYPE, "C"); }
};

TEST_F(Utf8Widths, WideCombiningAndEscapes) {
  EXPECT_EQ(DisplayWidth("cards"), 5u);
  EXPECT_EQ(DisplayWidth("\xe6\x9d\x90\xe8\xb3\xaa"), 4u);  // "材質"
  EXPECT_EQ(DisplayWidth("\xf0\x9f\x8e\xa8"), 2u);          // U+1F3A8 emoji
  EXPECT_EQ(DisplayWidth("e\xcc\x81t\xc3\xa9"), 3u);        // e + U+0301, t, é
  EXPECT_EQ(DisplayWidth("\033[32mok\033[0m"), 2u);         // colour takes none
  EXPECT_EQ(DisplayWidth("\xff"), 1u);                      // not UTF-8: one
}

TEST_F(Utf8Widths, ClipKeepsWholeCharactersWithinTheWidth) {
  const std::string wide = "\xe6\x9d\x90\xe8\xb3\xaa\xe6\x9d\x90\xe8\xb3\xaa";
  EXPECT_EQ(ClipToWidth(wide, 8), wide);  // 8 columns: fits
  // 7 columns: "..." and two wide characters (4 + 3); a third would not fit.
  EXPECT_EQ(ClipToWidth(wide, 7), "\xe6\x9d\x90\xe8\xb3\xaa...");
  EXPECT_EQ(ClipToWidth("abcdefghij", 6), "abc...");
}

TEST_F(Utf8Widths, JobTableAlignsWideLabels) {
  const std::string wide =
      "\xe6\x9d\x90\xe8\xb3\xaa\xe3\x83\x86\xe3\x82\xb9\xe3\x83\x88";  // 10
                                                                       // columns
  const std::string emoji = "\xf0\x9f\x8e\xa8 paint";  // 8 columns
  pb::Job a, b, c;
  a.set_id("j-1");
  a.set_label(wide);
  b.set_id("j-2");
  b.set_label(emoji);
  c.set_id("j-3");
  c.set_label("plain");
  const std::string table = FormatJobTable({a, b, c}, 1797328800000);
  // LABEL is 10 columns wide (the CJK label) plus two spaces before CREATED
  // ("-": never created); the padding is counted by hand here.
  EXPECT_NE(table.find("LABEL" + std::string(7, ' ') + "CREATED"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find(wide + "  -"), std::string::npos) << table;
  EXPECT_NE(table.find(emoji + std::string(4, ' ') + "-"), std::string::npos)
      << table;
  EXPECT_NE(table.find("plain" + std::string(7, ' ') + "-"), std::string::npos)
      << table;
}

pb::JobEvent Step(int iteration, int budget) {
  pb::JobEvent e;
  e.set_kind(pb::PROGRESS);
  e.set_stage("optimise");
  e.set_start("public");
  e.set_iteration(iteration);
  e.set_budget(budget);
  (*e.mutable_losses())["total"] = 0.0123456;
  (*e.mutable_losses())["mse"] = 0.0012345;
  (*e.mutable_losses())["vgg"] = 0.34567;
  e.set_eta_seconds(185);
  return e;
}

TEST(ProgressLine, FitsEveryWidthAndKeepsTheStepCount) {
  for (int columns : {12, 20, 40, 60, 80, 120, 200}) {
    const std::string line = ProgressLine(Step(120, 300), columns, false);
    EXPECT_LE(DisplayWidth(line), static_cast<size_t>(columns - 1))
        << columns << ": " << line;
    EXPECT_NE(line.find("120/300"), std::string::npos) << line;
  }
}

TEST(ProgressLine, DropsLossesFirstThenTheStartAndEta) {
  const std::string wide = ProgressLine(Step(150, 300), 200, false);
  EXPECT_NE(wide.find("vgg=0.3457"), std::string::npos) << wide;
  EXPECT_NE(wide.find("eta 3m 5s"), std::string::npos) << wide;
  EXPECT_EQ(wide.rfind("[####", 0), 0u) << wide;
  const std::string narrow = ProgressLine(Step(150, 300), 60, false);
  EXPECT_EQ(narrow.find("vgg="), std::string::npos) << narrow;
  EXPECT_NE(narrow.find("eta 3m 5s"), std::string::npos) << narrow;
  const std::string tiny = ProgressLine(Step(150, 300), 30, false);
  EXPECT_EQ(tiny.find("public"), std::string::npos) << tiny;
  EXPECT_EQ(tiny.find("eta"), std::string::npos) << tiny;
  EXPECT_NE(tiny.find('['), std::string::npos) << tiny;
}

TEST(ProgressLine, ColourAddsNoWidth) {
  const std::string plain = ProgressLine(Step(150, 300), 80, false);
  const std::string coloured = ProgressLine(Step(150, 300), 80, true);
  EXPECT_NE(coloured.find("\033[32m"), std::string::npos);
  EXPECT_EQ(DisplayWidth(coloured), DisplayWidth(plain));
}

TEST_F(Utf8Widths, WrapBreaksAtSpacesUnderTheValue) {
  const std::string block =
      "result:\n"
      "  files:      dif.png nom.png rgh.png spe.png summary.json "
      "render_00.png render_01.png\n"
      "  time:       1.2 s\n";
  const std::string wrapped = WrapToWidth(block, 40);
  std::istringstream lines(wrapped);
  std::string line, words;
  while (std::getline(lines, line)) {
    EXPECT_LE(DisplayWidth(line), 39u) << line;
    words += line + " ";
  }
  EXPECT_NE(wrapped.find("\n              spe.png"), std::string::npos)
      << wrapped;  // continued under the value
  EXPECT_NE(words.find("render_01.png"), std::string::npos);
  EXPECT_EQ(WrapToWidth(block, 0), block);  // not a terminal: unchanged
}

TEST(TerminalStyle, RedrawOnlyOnCapableTerminalsColourWithoutNoColor) {
  TerminalStyle s = StyleFor(true, "xterm-256color", nullptr);
  EXPECT_TRUE(s.redraw);
  EXPECT_TRUE(s.colour);
  s = StyleFor(true, "xterm", "1");
  EXPECT_TRUE(s.redraw);
  EXPECT_FALSE(s.colour);
  s = StyleFor(true, "dumb", nullptr);
  EXPECT_FALSE(s.redraw);
  EXPECT_FALSE(s.colour);
  s = StyleFor(true, nullptr, nullptr);
  EXPECT_FALSE(s.redraw);
  s = StyleFor(false, "xterm", nullptr);
  EXPECT_FALSE(s.redraw);
  EXPECT_FALSE(s.colour);
  EXPECT_TRUE(StyleFor(true, "xterm", "").colour);  // empty NO_COLOR: unset
}

// A pseudo-terminal on stdin (fd 0; the tests read nothing from it) of a
// given width, restored afterwards.
class PseudoTerminalOnStdin : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(openpty(&master_, &slave_, nullptr, nullptr, nullptr), 0);
    saved_stdin_ = dup(STDIN_FILENO);
    ASSERT_EQ(dup2(slave_, STDIN_FILENO), STDIN_FILENO);
  }
  void TearDown() override {
    dup2(saved_stdin_, STDIN_FILENO);
    for (int fd : {saved_stdin_, slave_, master_}) close(fd);
  }
  void Resize(int columns) {
    winsize size{};
    size.ws_row = 24;
    size.ws_col = static_cast<unsigned short>(columns);
    ASSERT_EQ(ioctl(slave_, TIOCSWINSZ, &size), 0);
  }
  int master_ = -1, slave_ = -1, saved_stdin_ = -1;
};

TEST_F(PseudoTerminalOnStdin, WidthIsReadAgainAfterSigwinch) {
  WatchWindowSize();
  Resize(100);
  raise(SIGWINCH);
  EXPECT_EQ(TerminalColumns(STDIN_FILENO), 100);
  Resize(60);  // the kernel signals the terminal's foreground group only
  EXPECT_EQ(TerminalColumns(STDIN_FILENO), 100) << "cached until SIGWINCH";
  raise(SIGWINCH);
  EXPECT_EQ(TerminalColumns(STDIN_FILENO), 60);
}

}  // namespace
}  // namespace mg::client
