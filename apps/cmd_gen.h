// `sparseface gen`: the datasets of PROTOCOLS.md, deterministic from seeds.
#pragma once

#include <CLI/CLI.hpp>

namespace sparseface::apps {

// Adds the subcommand; its callback sets `exit_code`.
void add_gen_command(CLI::App& app, int& exit_code);

}  // namespace sparseface::apps
