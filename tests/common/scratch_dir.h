// A fresh directory per test case: SPARSEFACE_TEST_TMP/<area>/<suite>.<test>,
// emptied and created, so test cases never see each other's files.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace sparseface::testing {

inline std::filesystem::path scratch_dir(const std::string& area) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path dir =
      std::filesystem::path(SPARSEFACE_TEST_TMP) / area / (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace sparseface::testing
