// The exit-code helper the CLI tests rely on: a process killed by a signal
// is -1, never one of the documented codes (0 done, 1 the job failed, 2 bad
// command line, 3 no usable face model), so an exact check fails on a crash.
#include <gtest/gtest.h>

#include "common/run_command.h"

namespace sparseface {
namespace {

TEST(RunCommand, ExitCodesAreExactAndACrashIsNoneOfThem) {
  for (int code : {0, 1, 2, 3}) {
    EXPECT_EQ(testing::run_command("sh -c 'exit " + std::to_string(code) + "'").exit_code, code);
  }
  // A segmentation fault and an abort, as a crashing binary would die.
  EXPECT_EQ(testing::run_command("sh -c 'kill -SEGV $$'").exit_code, -1);
  EXPECT_EQ(testing::run_command("sh -c 'kill -ABRT $$'").exit_code, -1);
  const testing::CommandRun echo = testing::run_command("echo hello");
  EXPECT_EQ(echo.exit_code, 0);
  EXPECT_EQ(echo.output, "hello\n");
}

}  // namespace
}  // namespace sparseface
