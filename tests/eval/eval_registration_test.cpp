// `sparseface eval registration`: the figures it computes from methods whose
// answers are known, and the command's output, JSON, PNG and exit codes.
#include <gtest/gtest.h>

#include "common/run_command.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

#include "eval/eval_registration.h"
#include "eval/registration_icp.h"
#include "common/file_bytes.h"
#include "common/scratch_dir.h"
#include "common/test_model.h"

namespace sparseface {
namespace {

using testing::CommandRun;
CommandRun run_stdout(const std::string& args) { return testing::run_sparseface(args, testing::Streams::kStdoutOnly); }

namespace fs = std::filesystem;
using eval::RegistrationMethod;

// Always answers the same transform (the identity: "no motion").
class FixedMethod final : public RegistrationMethod {
 public:
  std::string_view name() const override { return "fixed"; }
  Result<RigidTransform> register_pair(const SparseFrame&, const SparseFrame&) override {
    return RigidTransform::identity();
  }
};

// Refuses every pair.
class FailingMethod final : public RegistrationMethod {
 public:
  std::string_view name() const override { return "failing"; }
  Result<RigidTransform> register_pair(const SparseFrame&, const SparseFrame&) override {
    return Error{ErrorCode::kInvalidArgument, "no"};
  }
};

TEST(EvalRegistration, FiguresAreTheProtocolsErrorsOfTheAnswers) {
  std::vector<std::unique_ptr<RegistrationMethod>> methods;
  methods.push_back(std::make_unique<FixedMethod>());
  methods.push_back(std::make_unique<FailingMethod>());
  eval::RegistrationEvalOptions o;
  o.pairs = 4;
  o.first_pair = 2;
  o.quiet = true;
  auto report = eval::evaluate_registration(testing::face_model(), o, methods);
  ASSERT_TRUE(report.ok()) << report.error().message;
  ASSERT_EQ(report->methods.size(), 2u);

  // The identity's errors, computed here from the pairs' truth.
  const FaceSynthesizer synth(testing::face_model());
  std::vector<double> rotation, translation;
  for (std::uint32_t k = 0; k < 4; ++k) {
    auto pair = make_registration_pair(synth, RegistrationSet::kStandard, kStandardSetFirstIdentity + 2 + k);
    ASSERT_TRUE(pair.ok());
    rotation.push_back(angle_between(pair->truth.rotation, Quaternion::identity()) * 180.0 / M_PI);
    translation.push_back(
        (pair->truth.translation - RigidTransform::identity().translation_about(pair->centroid)).norm());
  }
  const eval::RegistrationFigures& fixed = report->methods[0];
  ASSERT_EQ(fixed.rotation_errors_deg.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_DOUBLE_EQ(fixed.rotation_errors_deg[k], rotation[k]);
    EXPECT_DOUBLE_EQ(fixed.translation_errors_mm[k], translation[k]);
  }
  EXPECT_DOUBLE_EQ(fixed.rotation_mean, (rotation[0] + rotation[1] + rotation[2] + rotation[3]) / 4);
  std::uint32_t expected_failures = 0;
  for (int k = 0; k < 4; ++k) expected_failures += (rotation[k] > 5.0 || translation[k] > 5.0) ? 1 : 0;
  EXPECT_EQ(fixed.failures, expected_failures);
  EXPECT_GT(fixed.failures, 0u);  // standard pairs are tens of degrees apart
  EXPECT_EQ(fixed.errors, 0u);

  const eval::RegistrationFigures& failing = report->methods[1];
  EXPECT_EQ(failing.errors, 4u);
  EXPECT_EQ(failing.failures, 4u);
  EXPECT_DOUBLE_EQ(failing.failure_rate, 1.0);
  EXPECT_TRUE(std::isnan(failing.rotation_mean));
  // JSON says null where there is no figure.
  const auto j = nlohmann::json::parse(eval::format_json(*report));
  EXPECT_TRUE(j["methods"][1]["rotation_deg"]["mean"].is_null());
}

TEST(EvalRegistration, IcpRefinementImprovesAPointToPointStart) {
  // Point-to-point ICP leaves about a degree; a few grid point-to-plane
  // iterations from there reach point-to-plane's accuracy.
  std::vector<std::unique_ptr<RegistrationMethod>> methods;
  methods.push_back(eval::make_icp_point_method());
  methods.push_back(eval::make_icp_refined_method(eval::make_icp_point_method(), 5));
  methods.push_back(eval::make_icp_plane_method());
  eval::RegistrationEvalOptions o;
  o.pairs = 6;
  o.quiet = true;
  auto report = eval::evaluate_registration(testing::face_model(), o, methods);
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_EQ(report->methods[1].method, "icp-point+icp");
  EXPECT_LT(report->methods[1].rotation_mean, 0.5 * report->methods[0].rotation_mean);
  EXPECT_LT(report->methods[1].rotation_mean, 1.5 * report->methods[2].rotation_mean);
  EXPECT_EQ(report->methods[1].failures, 0u);
}

TEST(EvalRegistrationCli, JsonHasEveryMethodAndIcpPlaneIsAccurate) {
  const CommandRun r = run_stdout("eval registration --set standard --pairs 3 --methods icp-plane,icp-point --json -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["set"], "standard");
  EXPECT_EQ(j["pairs"], 3);
  EXPECT_EQ(j["frames"], "sampled");
  EXPECT_EQ(j["frames_decoded"], 0);
  ASSERT_EQ(j["methods"].size(), 2u);
  EXPECT_EQ(j["methods"][0]["method"], "icp-plane");
  EXPECT_LT(j["methods"][0]["rotation_deg"]["mean"].get<double>(), 1.0);
  EXPECT_EQ(j["methods"][0]["failures"], 0);
  EXPECT_GT(j["methods"][0]["time_per_pair_ms"]["mean"].get<double>(), 0.0);
}

TEST(EvalRegistrationCli, DecodedFramesComeFromTheSpeckleDecoder) {
  // Validation identities: the decoded frames of the same faces and poses, registered as accurately.
  const CommandRun r = run_stdout(
      "eval registration --set standard --pairs 3 --first-identity 100000 --frame-source decoded --methods icp-plane "
      "--json -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["frames"], "decoded");
  EXPECT_EQ(j["frames_decoded"], 6);  // two IR frames a pair went through the decoder
  // A decoded face at ~300 mm has about a thousand points (the sampled frames: about as many).
  EXPECT_GT(j["points_per_frame"].get<double>(), 700.0);
  EXPECT_LT(j["points_per_frame"].get<double>(), 1400.0);
  EXPECT_LT(j["methods"][0]["rotation_deg"]["mean"].get<double>(), 1.0);
  EXPECT_EQ(j["methods"][0]["failures"], 0);
  const CommandRun bad =
      run_stdout("eval registration --pairs 1 --frame-source decoded --sensor-config /nonexistent -q");
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_EQ(run_stdout("eval registration --pairs 1 --frame-source painted").exit_code, 2);
}

TEST(EvalRegistrationCli, TableAndPng) {
  const fs::path dir = fs::path(SPARSEFACE_TEST_TMP) / "eval_registration_png";
  fs::remove_all(dir);
  const CommandRun r = run_stdout(
      "eval registration --set difficult --pairs 2 --first-pair 5 --methods icp-plane -q --png " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("difficult set, 2 pairs (identities 1010005..1010006)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("icp-plane"), std::string::npos);
  const fs::path png = dir / "registration_difficult_cdf.png";
  ASSERT_TRUE(fs::exists(png));
  std::ifstream f(png, std::ios::binary);
  const std::string bytes{std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
}

// The shipped method (two DRNet passes on the int8 runtime, then ICP) on five
// validation pairs of each set (identities 100,000..100,004): every pair
// registered, its errors near the model card's.
// Bounds about twice the measured (bench/README.md, "Margins of the tests").
TEST(EvalRegistrationCli, ShippedDrnetMethodRegistersValidationPairs) {
  struct Bound {
    const char* set;
    double rotation_mean, rotation_p95, translation_mean;
  };
  for (const Bound& b : {Bound{"standard", 0.2, 0.35, 0.25}, Bound{"difficult", 0.32, 1.1, 0.66}}) {
    const CommandRun r =
        run_stdout(std::string("eval registration --set ") + b.set +
                   " --methods drnet2+icp-int8,drnet-int8 --first-identity 100000 --pairs 5 --json -q");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto j = nlohmann::json::parse(r.output);
    EXPECT_EQ(j["pairs"], 5);
    ASSERT_EQ(j["methods"].size(), 2u);
    const auto& shipped = j["methods"][0];
    EXPECT_EQ(shipped["method"], "drnet2+icp-int8");
    EXPECT_EQ(shipped["failures"], 0) << b.set;
    const double rot = shipped["rotation_deg"]["mean"].get<double>(),
                 rot95 = shipped["rotation_deg"]["p95"].get<double>();
    const double mm = shipped["translation_mm"]["mean"].get<double>();
    const double one_pass = j["methods"][1]["rotation_deg"]["mean"].get<double>();
    std::printf(
        "[ eval     ] %s, 5 validation pairs: drnet2+icp-int8 rotation mean %.4f deg, p95 %.4f deg, translation "
        "mean %.4f mm; drnet-int8 rotation mean %.4f deg\n",
        b.set, rot, rot95, mm, one_pass);
    EXPECT_GT(rot, 0.0) << b.set;  // a real estimate, not the truth echoed
    EXPECT_LT(rot, b.rotation_mean) << b.set;
    EXPECT_LT(rot95, b.rotation_p95) << b.set;
    EXPECT_LT(mm, b.translation_mean) << b.set;
    EXPECT_LT(rot, 0.5 * one_pass) << b.set;  // the second pass and ICP do their part
  }
}

// A DRNet method whose --drnet-model is missing or damaged: the job fails
// (exit code 1, not a usage error, not a crash) with a message naming the file.
TEST(EvalRegistrationCli, MissingOrDamagedDrnetModelFailsNamingTheFile) {
  const fs::path dir = testing::scratch_dir("eval");
  const fs::path missing = dir / "no_such_drnet.sfnn";
  const CommandRun a = testing::run_sparseface(
      "eval registration --pairs 1 --methods drnet2+icp-int8 -q --drnet-model " + missing.string());
  EXPECT_EQ(a.exit_code, 1) << a.output;
  EXPECT_NE(a.output.find(missing.string()), std::string::npos) << a.output;

  // The shipped file cut to half its length.
  const fs::path shipped = fs::path(SPARSEFACE_SOURCE_DIR) / "models/drnet/drnet.sfnn";
  std::vector<std::uint8_t> bytes = testing::read_bytes(shipped);
  ASSERT_GT(bytes.size(), 1000u);
  bytes.resize(bytes.size() / 2);
  const fs::path truncated = dir / "truncated_drnet.sfnn";
  testing::write_bytes(truncated, bytes);
  for (const char* method : {"drnet2+icp-int8", "drnet"}) {  // the int8 and the fp32 readers
    const CommandRun b = testing::run_sparseface(std::string("eval registration --pairs 1 -q --methods ") + method +
                                                 " --drnet-model " + truncated.string());
    EXPECT_EQ(b.exit_code, 1) << method << ": " << b.output;
    EXPECT_NE(b.output.find(truncated.string()), std::string::npos) << method << ": " << b.output;
  }
}

TEST(EvalRegistrationCli, BadOptionsAreRefused) {
  EXPECT_EQ(run_stdout("eval registration --set sideways --pairs 1").exit_code, 2);
  EXPECT_EQ(run_stdout("eval registration --pairs 0").exit_code, 2);
  EXPECT_EQ(run_stdout("eval registration --pairs 1 --methods no-such-method").exit_code, 2);
  EXPECT_EQ(run_stdout("eval registration --pairs 1 --facemodel /nonexistent/model -q").exit_code, 3);
  const CommandRun list = run_stdout("eval registration --list-methods");
  EXPECT_EQ(list.exit_code, 0);
  EXPECT_NE(list.output.find("icp-plane"), std::string::npos);
}

}  // namespace
}  // namespace sparseface
