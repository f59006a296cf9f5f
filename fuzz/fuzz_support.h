// What the fuzz targets share: input bytes as a file that the loaders can open, and the rule that
// a loader may only ever fail with its own error type.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

namespace terrain::fuzz {

// `bytes` written to a file named `name` in a folder of this process on tmpfs (/dev/shm when
// there is one); returns its path. The same path each time: one input at a time.
[[nodiscard]] std::string WriteInput(const std::string& name, std::string_view bytes);

// The folder WriteInput uses (created on first use), for targets that write several files.
[[nodiscard]] const std::string& InputFolder();

// A fault the target found: abort, so that libFuzzer (or the replay) reports it with the input.
[[noreturn]] inline void Fault() { std::abort(); }

}  // namespace terrain::fuzz
