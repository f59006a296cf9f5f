// tf-load's output: an aligned table for people, or one JSON object for scripts/loadtest.
#pragma once

#include <optional>
#include <string>

#include "load_run.h"

namespace terrain::load {

// `ceiling`: the same load against the null service, when it ran.
[[nodiscard]] std::string FormatTable(const std::string& label, const LoadSpec& spec,
                                      const LoadReport& service,
                                      const std::optional<LoadReport>& ceiling);
[[nodiscard]] std::string FormatJson(const std::string& label, const LoadSpec& spec,
                                     const LoadReport& service,
                                     const std::optional<LoadReport>& ceiling);

}  // namespace terrain::load
