// Runs the sparseface executable (SPARSEFACE_EXE) as a separate process, as
// a user or a script would, and keeps its exit code and output.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace sparseface::testing {

struct CommandRun {
  // The process's exit status, or -1 when it did not exit (killed by a
  // signal: a crash, an abort) or could not be started. The documented
  // codes are 0..3 (README), so a crash never passes a check for one of them:
  // compare with the exact code, never with EXPECT_NE(code, 0).
  int exit_code = -1;
  std::string output;
};

enum class Streams { kStdoutAndStderr, kStdoutOnly };

// `command` through /bin/sh; `exec` makes the command the shell's own
// process, so that its death by a signal reaches pclose as that (the shell
// would otherwise report it as an exit status of 128 + the signal).
inline CommandRun run_command(const std::string& command, Streams streams = Streams::kStdoutAndStderr) {
  const std::string line = "exec " + command + (streams == Streams::kStdoutAndStderr ? " 2>&1" : " 2>/dev/null");
  CommandRun r;
  FILE* pipe = popen(line.c_str(), "r");
  if (pipe == nullptr) return r;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) r.output += buffer;
  const int status = pclose(pipe);
  r.exit_code = status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

inline CommandRun run_sparseface(const std::string& args, Streams streams = Streams::kStdoutAndStderr) {
  return run_command(std::string(SPARSEFACE_EXE) + " " + args, streams);
}

}  // namespace sparseface::testing
