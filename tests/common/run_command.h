// Runs the sparseface executable (SPARSEFACE_EXE) as a separate process, as
// a user or a script would, and keeps its exit code and output.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace sparseface::testing {

struct CommandRun {
  int exit_code = -1;
  std::string output;
};

enum class Streams { kStdoutAndStderr, kStdoutOnly };

inline CommandRun run_sparseface(const std::string& args, Streams streams = Streams::kStdoutAndStderr) {
  const std::string command = std::string(SPARSEFACE_EXE) + " " + args +
                              (streams == Streams::kStdoutAndStderr ? " 2>&1" : " 2>/dev/null");
  CommandRun r;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return r;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) r.output += buffer;
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace sparseface::testing
