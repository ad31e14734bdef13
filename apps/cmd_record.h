// `sparseface record`: IR frames from the simulated module into a recording
// that `ReplaySource` plays back bit for bit.
#pragma once

#include <CLI/CLI.hpp>

namespace sparseface::apps {

void add_record_command(CLI::App& app, int& exit_code);

}  // namespace sparseface::apps
