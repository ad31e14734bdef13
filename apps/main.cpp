// sparseface: the command-line entry point. Each subcommand lives in its
// own cmd_<name>.cpp.
#include <CLI/CLI.hpp>
#include <iostream>

#include "apps/cmd_bench.h"
#include "apps/cmd_demo.h"
#include "apps/cmd_eval.h"
#include "apps/cmd_gen.h"
#include "apps/cmd_nn.h"
#include "apps/cmd_record.h"
#include "apps/options.h"

int main(int argc, char** argv) {
  using namespace sparseface::apps;
  CLI::App app{"sparseface: face unlock from sequential sparse 3D frames"};
  app.set_version_flag("--version", "sparseface " SPARSEFACE_VERSION);
  app.require_subcommand(1);
  int exit_code = kExitOk;
  add_bench_command(app, exit_code);
  add_demo_command(app, exit_code);
  add_eval_command(app, exit_code);
  add_gen_command(app, exit_code);
  add_nn_command(app, exit_code);
  add_record_command(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }
  return exit_code;
}
