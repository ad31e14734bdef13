// `sparseface nn`: tools for the int8 runtime's model files (nn/FORMAT.md).
//   nn quantize   fp32 model + calibration inputs -> model with its int8 section,
//                 and the error each layer adds
#pragma once

#include <CLI/CLI.hpp>

namespace sparseface::apps {

void add_nn_command(CLI::App& app, int& exit_code);

}  // namespace sparseface::apps
