// `sparseface eval recognition` and `eval unlock` end to end on a few scans
// of the test sets with the shipped networks: JSON with the protocol's
// figures in range, PNGs written, and clear refusals with usable exit codes.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "common/run_command.h"

namespace sparseface {
namespace {

namespace fs = std::filesystem;
using testing::CommandRun;
CommandRun run(const std::string& args) { return testing::run_sparseface(args); }

TEST(EvalRecognitionCli, ReportsEveryMethodWithItsFigures) {
  const fs::path dir = fs::path(SPARSEFACE_TEST_TMP) / "eval_recognition_cli";
  fs::remove_all(dir);
  const CommandRun r =
      run("eval recognition --set C --setting F,Hf --precision int8 --probes 24 --json -q --png " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["gallery"], 123);
  EXPECT_EQ(j["probes"], 24);
  ASSERT_EQ(j["methods"].size(), 3u);  // F int8, Hf int8, depth-rms
  EXPECT_EQ(j["methods"][0]["name"], "F int8");
  EXPECT_EQ(j["methods"][2]["name"], "depth-rms");
  for (const auto& m : j["methods"]) {
    const double rank1 = m["rank1"];
    EXPECT_GE(rank1, 0.0);
    EXPECT_LE(rank1, 1.0);
    EXPECT_EQ(m["cmc"].size(), 10u);
    EXPECT_EQ(m["genuine_pairs"], 24);
    EXPECT_EQ(m["impostor_pairs"], 24 * 122);
  }
  // Set C is frontal: the shipped network identifies most of these probes.
  EXPECT_GT(double(j["methods"][0]["rank1"]), 0.7);
  EXPECT_TRUE(fs::exists(dir / "recognition_C_cmc.png"));
  EXPECT_TRUE(fs::exists(dir / "recognition_C_roc.png"));
}

TEST(EvalRecognitionCli, RefusesWhatItCannotDo) {
  EXPECT_EQ(run("eval recognition --setting X -q").exit_code, 2);
  EXPECT_EQ(run("eval recognition --set Q -q").exit_code, 2);
  const CommandRun missing = run("eval recognition --models /nonexistent --setting F -q");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("frnet_F.sfnn"), std::string::npos) << missing.output;
}

TEST(EvalUnlockCli, SmallPopulationEndsWithTheFiguresAndTheirCounts) {
  const CommandRun r =
      run("eval unlock --enrolled 3 --genuine 2 --comparisons 30 --validation-enrolled 3 --validation-comparisons 30 "
          "--latency-attempts 2 --json -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["enrolled"], 3);
  EXPECT_EQ(j["templates"], 9);
  EXPECT_EQ(j["genuine_attempts"], 6);
  EXPECT_EQ(j["impostor_comparisons"], 30);
  ASSERT_EQ(j["points"].size(), 2u);
  for (const auto& p : j["points"]) {
    EXPECT_EQ(double(p["far"]) * 30.0, double(p["false_accepts"]));
    EXPECT_GE(double(p["far_upper95"]), double(p["far"]));
  }
  EXPECT_EQ(j["latency_ms"]["attempts"], 2);
  EXPECT_EQ(run("eval unlock --frnet-model /nonexistent.sfnn -q").exit_code, 1);
}

}  // namespace
}  // namespace sparseface
