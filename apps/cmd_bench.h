// `sparseface bench nn`: whole networks at batch 1 on one thread, on our
// fp32 path and our int8 path per kernel path (and, with --torch, PyTorch's
// figures from bench/torch_nn_bench.py on the same architectures).
#pragma once

#include <CLI/CLI.hpp>

namespace sparseface::apps {

void add_bench_command(CLI::App& app, int& exit_code);

}  // namespace sparseface::apps
