// printable(): what the CLI does to every string a daemon sends before it
// reaches a terminal.
#include <gtest/gtest.h>

#include <string>

#include "client/terminal_text.h"

using chute::cli::printable;

TEST(TerminalText, ControlCharactersBecomeVisibleEscapes) {
  EXPECT_EQ(printable("a\x1b[2Jb"), "a\\x1b[2Jb");
  EXPECT_EQ(printable("line1\nline2\r\t"), "line1\\nline2\\r\\t");
  EXPECT_EQ(printable(std::string("nul\0x", 5)), "nul\\x00x");
  EXPECT_EQ(printable("del\x7f"), "del\\x7f");
}

TEST(TerminalText, ValidUtf8IsKeptAndC1AndInvalidBytesEscaped) {
  EXPECT_EQ(printable("\xe6\xb5\x81\xe5\x8b\x95 flow"), "\xe6\xb5\x81\xe5\x8b\x95 flow");  // 流動
  EXPECT_EQ(printable("\xc2\x9b" "2J"), "\\xc2\\x9b2J");  // U+009B, the 8-bit CSI
  EXPECT_EQ(printable("bad\xff\xc3"), "bad\\xff\\xc3");
  EXPECT_EQ(printable("\xc0\xaf"), "\\xc0\\xaf");  // overlong '/'
}

TEST(TerminalText, LongTextIsCutWithTheCountOfWhatWasLeftOut) {
  const std::string name(70000, 'n');
  const std::string shown = printable(name);
  EXPECT_EQ(shown, std::string(200, 'n') + "...(69800 more bytes)");
  EXPECT_EQ(printable(name, 0), name);
  // A multi-byte character that the cut would split is dropped whole.
  EXPECT_EQ(printable("ab\xe6\xb5\x81", 3), "ab...(3 more bytes)");
}
