// `sparseface nn`: tools for the int8 runtime's model files (nn/FORMAT.md).
//   nn quantize   fp32 model + calibration inputs -> model with its int8 section,
//                 and the error each layer adds
//   nn info       what a model file holds (cmd_nn_info.cpp)
#pragma once

#include <CLI/CLI.hpp>

namespace sparseface::apps {

void add_nn_command(CLI::App& app, int& exit_code);
// `nn info`, added to the `nn` subcommand by add_nn_command.
void add_nn_info_command(CLI::App& nn_app, int& exit_code);

}  // namespace sparseface::apps
