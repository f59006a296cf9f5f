#include "terrain/text_safety.h"

#include <cstdint>
#include <cstdio>

namespace terrain {
namespace {

// The length of the well-formed UTF-8 sequence starting at text[i], or 0 when there is none.
size_t Utf8SequenceLength(std::string_view text, size_t i) {
    const auto byte = [&](size_t k) { return static_cast<uint8_t>(text[k]); };
    const uint8_t b0 = byte(i);
    if (b0 < 0x80) return 1;
    size_t length = 0;
    uint8_t low = 0x80, high = 0xBF;  // the allowed range of the second byte (RFC 3629, table 3)
    if (b0 >= 0xC2 && b0 <= 0xDF) {
        length = 2;
    } else if (b0 >= 0xE0 && b0 <= 0xEF) {
        length = 3;
        if (b0 == 0xE0) low = 0xA0;   // no overlong forms
        if (b0 == 0xED) high = 0x9F;  // no surrogates
    } else if (b0 >= 0xF0 && b0 <= 0xF4) {
        length = 4;
        if (b0 == 0xF0) low = 0x90;   // no overlong forms
        if (b0 == 0xF4) high = 0x8F;  // at most U+10FFFF
    } else {
        return 0;
    }
    if (text.size() - i < length) return 0;
    if (byte(i + 1) < low || byte(i + 1) > high) return 0;
    for (size_t k = 2; k < length; ++k) {
        if ((byte(i + k) & 0xC0) != 0x80) return 0;
    }
    return length;
}

bool IsControl(std::string_view text, size_t i, size_t length) {
    const auto b0 = static_cast<uint8_t>(text[i]);
    if (length == 1) return (b0 < 0x20 && b0 != '\t') || b0 == 0x7F;
    // C1 controls U+0080..U+009F are encoded as C2 80 .. C2 9F.
    return length == 2 && b0 == 0xC2 && static_cast<uint8_t>(text[i + 1]) <= 0x9F;
}

void AppendEscaped(std::string& out, uint8_t b) {
    char hex[5];
    std::snprintf(hex, sizeof(hex), "\\x%02X", b);
    out += hex;
}

}  // namespace

bool IsValidUtf8(std::string_view text) {
    for (size_t i = 0; i < text.size();) {
        const size_t length = Utf8SequenceLength(text, i);
        if (length == 0) return false;
        i += length;
    }
    return true;
}

std::string EscapeForMessage(std::string_view text) {
    std::string out;
    out.reserve(text.size());
    for (size_t i = 0; i < text.size();) {
        const size_t length = Utf8SequenceLength(text, i);
        if (length == 0) {
            AppendEscaped(out, static_cast<uint8_t>(text[i]));
            ++i;
        } else if (IsControl(text, i, length)) {
            for (size_t k = 0; k < length; ++k)
                AppendEscaped(out, static_cast<uint8_t>(text[i + k]));
            i += length;
        } else {
            out.append(text.substr(i, length));
            i += length;
        }
    }
    return out;
}

}  // namespace terrain
