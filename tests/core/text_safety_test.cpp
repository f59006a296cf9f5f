#include "terrain/text_safety.h"

#include <gtest/gtest.h>

#include <string>

namespace terrain {
namespace {

TEST(TextSafety, ValidUtf8IsRecognised) {
    EXPECT_TRUE(IsValidUtf8(""));
    EXPECT_TRUE(IsValidUtf8("plain ASCII"));
    EXPECT_TRUE(IsValidUtf8("H\xC3\xA4meenlinna"));  // ä
    EXPECT_TRUE(IsValidUtf8("\xE2\x82\xAC"));        // €
    EXPECT_TRUE(IsValidUtf8("\xF0\x9F\x97\xBA"));    // U+1F5FA, four bytes
    EXPECT_TRUE(IsValidUtf8("\xF4\x8F\xBF\xBF"));    // U+10FFFF, the last code point
}

TEST(TextSafety, MalformedUtf8IsRefused) {
    EXPECT_FALSE(IsValidUtf8("H\xE4meenlinna"));    // Latin-1 ä
    EXPECT_FALSE(IsValidUtf8("\xC0\xAF"));          // overlong '/'
    EXPECT_FALSE(IsValidUtf8("\xE0\x80\xAF"));      // overlong, three bytes
    EXPECT_FALSE(IsValidUtf8("\xED\xA0\x80"));      // a UTF-16 surrogate
    EXPECT_FALSE(IsValidUtf8("\xF4\x90\x80\x80"));  // above U+10FFFF
    EXPECT_FALSE(IsValidUtf8("\xE2\x82"));          // truncated
    EXPECT_FALSE(IsValidUtf8("\x80"));              // a lone continuation byte
    EXPECT_FALSE(IsValidUtf8("\xFF"));
}

TEST(TextSafety, EscapeKeepsTextAndEscapesControlsAndBadBytes) {
    EXPECT_EQ(EscapeForMessage("dem.tif: band 1"), "dem.tif: band 1");
    EXPECT_EQ(EscapeForMessage("tab\tkept"), "tab\tkept");
    EXPECT_EQ(EscapeForMessage("H\xC3\xA4me"), "H\xC3\xA4me");
    EXPECT_EQ(EscapeForMessage("H\xE4me"), "H\\xE4me");
    // A terminal escape (clear screen) and a newline cannot reach a terminal or split a log line.
    EXPECT_EQ(EscapeForMessage("bad \x1B[2J line\n"), "bad \\x1B[2J line\\x0A");
    EXPECT_EQ(EscapeForMessage(std::string("nul\0byte", 8)), "nul\\x00byte");
    EXPECT_EQ(EscapeForMessage("del\x7F"), "del\\x7F");
    EXPECT_EQ(EscapeForMessage("c1 \xC2\x9B"), "c1 \\xC2\\x9B");  // CSI as a C1 control
}

TEST(TextSafety, EscapedTextIsAlwaysValidUtf8) {
    // Every byte value, alone and after a lead byte.
    for (int a = 0; a < 256; ++a) {
        for (int b = 0; b < 256; b += 17) {
            const std::string raw{static_cast<char>(a), static_cast<char>(b)};
            const std::string escaped = EscapeForMessage(raw);
            ASSERT_TRUE(IsValidUtf8(escaped)) << a << " " << b;
            for (const char c : escaped) {
                const auto u = static_cast<unsigned char>(c);
                ASSERT_FALSE((u < 0x20 && u != '\t') || u == 0x7F) << a << " " << b;
            }
        }
    }
}

}  // namespace
}  // namespace terrain
