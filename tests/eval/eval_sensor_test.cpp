// `sparseface eval sensor`: its figures against their definitions (PROTOCOLS.md
// "Sensor"), on validation identities, and its refusals.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "common/run_command.h"

namespace sparseface {
namespace {

using testing::CommandRun;

TEST(EvalSensorCli, SharesFollowFromTheCountsAndOursAreRightMoreOftenThanSgbm) {
  const CommandRun r = testing::run_sparseface(
      "eval sensor --frames 3 --distances 300 500 --first-identity 100000 --json -q", testing::Streams::kStdoutOnly);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  ASSERT_EQ(j["distances"].size(), 2u);
  for (const auto& d : j["distances"]) {
    const double visible = d["missed_visible_dots"]["visible"].get<double>();
    ASSERT_GT(visible, 300.0);
    for (const char* method : {"sparseface", "opencv_sgbm", "opencv_bm"}) {
      const auto& m = d["methods"][method];
      const double decoded = m["decoded"].get<double>(), outliers = m["outliers"].get<double>();
      EXPECT_DOUBLE_EQ(m["decoded_share"].get<double>(), decoded / visible) << method;
      EXPECT_DOUBLE_EQ(m["outlier_share"].get<double>(), outliers / decoded) << method;
      EXPECT_DOUBLE_EQ(m["within_5mm_share"].get<double>(), (decoded - outliers) / visible) << method;
    }
    // SGBM has a disparity at nearly every visible dot, but more of them are
    // wrong: fewer within 5 mm of the true surface than ours.
    EXPECT_GT(d["methods"]["sparseface"]["within_5mm_share"].get<double>(),
              d["methods"]["opencv_sgbm"]["within_5mm_share"].get<double>())
        << d["distance_mm"];
  }
  // The goal at 300 mm: at least 95% of the visible dots decoded; with
  // at most 0.5% outliers that leaves over 94.5% right.
  EXPECT_GT(j["distances"][0]["methods"]["sparseface"]["within_5mm_share"].get<double>(), 0.945);
}

TEST(EvalSensorCli, RefusesABadDistance) {
  // A distance outside [10, 10000] mm is a bad command line: exit code 2
  // exactly (README), which a crash (-1 from run_sparseface) never equals.
  for (const char* distances : {"5", "20000", "300,-5"}) {
    const CommandRun r = testing::run_sparseface(std::string("eval sensor --frames 1 -q --distances ") + distances);
    EXPECT_EQ(r.exit_code, 2) << distances << ": " << r.output;
    EXPECT_NE(r.output.find("--distances"), std::string::npos) << distances << ": " << r.output;
  }
  const CommandRun r = testing::run_sparseface("eval sensor --frames 1 --sensor-config-typo x -q");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  // A sensor file that is not there: the job fails (1).
  const CommandRun missing = testing::run_sparseface("eval sensor --frames 1 -q --config /nonexistent/sensor.toml");
  EXPECT_EQ(missing.exit_code, 1) << missing.output;
  EXPECT_NE(missing.output.find("/nonexistent/sensor.toml"), std::string::npos) << missing.output;
}

}  // namespace
}  // namespace sparseface
