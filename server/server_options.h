// tf-server's command line: every ServerConfig field as an option, each also an environment
// variable TERRAIN_<NAME> (for containers); the command line wins.
#pragma once

#include <CLI/CLI.hpp>

#include "server_config.h"

namespace terrain::server {

void AddServerOptions(CLI::App& app, ServerConfig& config);

}  // namespace terrain::server
