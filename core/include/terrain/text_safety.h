// Text that leaves the process (error messages, log lines, proto string fields) must be valid
// UTF-8 and free of terminal control sequences, whatever bytes a file or a peer supplied.
#pragma once

#include <string>
#include <string_view>

namespace terrain {

// Whether `text` is well-formed UTF-8 (RFC 3629: no overlong forms, no surrogates, at most
// U+10FFFF). Protobuf string fields must be.
[[nodiscard]] bool IsValidUtf8(std::string_view text);

// `text` made safe to print: control characters (C0 but tab, DEL, C1) and every byte that is not
// part of a well-formed UTF-8 sequence become "\xNN"; everything else is kept. The result is
// valid UTF-8 and never moves a terminal's cursor. Idempotent on its own output except that a
// literal backslash stays a backslash (so the escape is for people, not reversible).
[[nodiscard]] std::string EscapeForMessage(std::string_view text);

}  // namespace terrain
