// `sparseface eval`: the protocols' measurements.
#pragma once

#include <CLI/CLI.hpp>
#include <iostream>
#include <string>

#include "apps/options.h"
#include "common/result.h"

namespace sparseface::apps {

void add_eval_command(CLI::App& app, int& exit_code);
// Its subcommands that live in files of their own.
void add_eval_recognition_command(CLI::App& eval, int& exit_code);
void add_eval_unlock_command(CLI::App& eval, int& exit_code);

// The end of an eval subcommand: its error, or the report as a table or JSON
// (format_table / format_json, found beside the report's type), then its PNGs
// written by write_pngs(dir, report) when a directory is given, named in
// `images` unless the output is JSON. Returns the exit code.
template <typename Report, typename WritePngs>
int print_eval_report(const std::string& tool, const Result<Report>& report, bool json, const std::string& png_dir,
                      WritePngs&& write_pngs, const std::string& images) {
  if (!report) {
    std::cerr << tool << ": " << report.error().message << "\n";
    return kExitFailure;
  }
  std::cout << (json ? format_json(*report) + "\n" : format_table(*report));
  if (png_dir.empty()) return kExitOk;
  if (Status s = write_pngs(png_dir, *report); !s) {
    std::cerr << tool << ": " << s.error().message << "\n";
    return kExitFailure;
  }
  if (!json) std::cout << images << "\n";
  return kExitOk;
}

}  // namespace sparseface::apps
