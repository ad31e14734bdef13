// `sparseface demo`: what a newcomer runs first.
#pragma once

#include <CLI/CLI.hpp>

namespace sparseface::apps {

void add_demo_command(CLI::App& app, int& exit_code);

}  // namespace sparseface::apps
