// `sparseface eval`: the protocols' measurements.
#pragma once

#include <CLI/CLI.hpp>

namespace sparseface::apps {

void add_eval_command(CLI::App& app, int& exit_code);
// Its subcommands that live in files of their own.
void add_eval_recognition_command(CLI::App& eval, int& exit_code);
void add_eval_unlock_command(CLI::App& eval, int& exit_code);

}  // namespace sparseface::apps
