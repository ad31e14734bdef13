// load_sensor_config and config/sensor.toml: the shipped file is exactly the
// struct's defaults and lists every key, an override file changes exactly the
// fields it sets, and every kind of mistake is refused with a message that
// names the file and the key.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "common/scratch_dir.h"
#include "capture/sensor_config.h"

namespace sparseface {
namespace {

const std::filesystem::path kShipped =
    std::filesystem::path(__FILE__).parent_path().parent_path().parent_path() / "config/sensor.toml";

std::filesystem::path scratch_dir() { return testing::scratch_dir("capture"); }

Result<SensorConfig> load_text(const std::string& text, const std::string& name = "bad.toml") {
  const auto path = scratch_dir() / name;
  std::ofstream(path, std::ios::binary) << text;
  return load_sensor_config(path);
}

// Every field, by name, so a failure says which.
void expect_config_eq(const SensorConfig& a, const SensorConfig& b) {
  EXPECT_EQ(a.camera.width, b.camera.width);
  EXPECT_EQ(a.camera.height, b.camera.height);
  EXPECT_EQ(a.camera.focal_px, b.camera.focal_px);
  EXPECT_EQ(a.camera.cx, b.camera.cx);
  EXPECT_EQ(a.camera.cy, b.camera.cy);
  EXPECT_EQ(a.projector.baseline_mm, b.projector.baseline_mm);
  EXPECT_EQ(a.projector.focal_px, b.projector.focal_px);
  EXPECT_EQ(a.projector.dot_count, b.projector.dot_count);
  EXPECT_EQ(a.projector.pattern_seed, b.projector.pattern_seed);
  EXPECT_EQ(a.projector.min_dot_spacing_px, b.projector.min_dot_spacing_px);
  EXPECT_EQ(a.photometry.bits_per_pixel, b.photometry.bits_per_pixel);
  EXPECT_EQ(a.photometry.spot_sigma_px, b.photometry.spot_sigma_px);
  EXPECT_EQ(a.photometry.peak_electrons_300mm, b.photometry.peak_electrons_300mm);
  EXPECT_EQ(a.photometry.ambient_electrons, b.photometry.ambient_electrons);
  EXPECT_EQ(a.photometry.ambient_gradient, b.photometry.ambient_gradient);
  EXPECT_EQ(a.photometry.read_noise_electrons, b.photometry.read_noise_electrons);
  EXPECT_EQ(a.photometry.electrons_per_dn, b.photometry.electrons_per_dn);
  EXPECT_EQ(a.photometry.albedo, b.photometry.albedo);
  EXPECT_EQ(a.photometry.noise, b.photometry.noise);
  EXPECT_EQ(a.frame_rate_hz, b.frame_rate_hz);
  EXPECT_EQ(a.reference_distance_mm, b.reference_distance_mm);
  EXPECT_EQ(a.min_depth_mm, b.min_depth_mm);
  EXPECT_EQ(a.max_depth_mm, b.max_depth_mm);
}

// Every key the format has, as "table.key" ("key" at the top level).
const std::vector<std::string> kAllKeys = {
    "frame_rate_hz",
    "reference_distance_mm",
    "min_depth_mm",
    "max_depth_mm",
    "camera.width",
    "camera.height",
    "camera.focal_px",
    "camera.cx",
    "camera.cy",
    "projector.baseline_mm",
    "projector.focal_px",
    "projector.dot_count",
    "projector.pattern_seed",
    "projector.min_dot_spacing_px",
    "photometry.bits_per_pixel",
    "photometry.spot_sigma_px",
    "photometry.peak_electrons_300mm",
    "photometry.ambient_electrons",
    "photometry.ambient_gradient",
    "photometry.read_noise_electrons",
    "photometry.electrons_per_dn",
    "photometry.albedo",
    "photometry.noise",
};

// A TOML line setting `key` ("table.key" as a dotted key) to `value`.
std::string setting(const std::string& key, const std::string& value) { return key + " = " + value + "\n"; }

void expect_refused(const Result<SensorConfig>& loaded, ErrorCode code, const std::vector<std::string>& parts) {
  ASSERT_FALSE(loaded) << "accepted";
  EXPECT_EQ(loaded.error().code, code) << loaded.error().message;
  EXPECT_NE(loaded.error().message.find("bad.toml"), std::string::npos) << loaded.error().message;
  for (const std::string& part : parts) {
    EXPECT_NE(loaded.error().message.find(part), std::string::npos)
        << "no \"" << part << "\" in: " << loaded.error().message;
  }
}

TEST(ConfigShipped, LoadsToExactlyTheDefaults) {
  Result<SensorConfig> loaded = load_sensor_config(kShipped);
  ASSERT_TRUE(loaded) << loaded.error().message;
  expect_config_eq(SensorConfig{}, *loaded);
}

TEST(ConfigShipped, ListsEveryKeyInItsTable) {
  std::ifstream in(kShipped);
  ASSERT_TRUE(in) << kShipped;
  std::vector<std::string> found;
  std::string table, line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (line[0] == '[') {
      table = line.substr(1, line.find(']') - 1);
      continue;
    }
    const std::string key = line.substr(0, line.find(' '));
    found.push_back(table.empty() ? key : table + "." + key);
  }
  EXPECT_EQ(found, kAllKeys);
}

TEST(ConfigShipped, AnEmptyFileIsTheDefaults) {
  Result<SensorConfig> loaded = load_text("# nothing overridden\n", "empty.toml");
  ASSERT_TRUE(loaded) << loaded.error().message;
  expect_config_eq(SensorConfig{}, *loaded);
}

TEST(ConfigOverride, ChangesExactlyTheFieldsItSets) {
  Result<SensorConfig> loaded = load_text(
      "max_depth_mm = 900.5\n"
      "[camera]\n"
      "width = 320\n"
      "height = 240\n"
      "cx = 159.5\n"
      "cy = 120\n"  // an integer where a double is expected
      "[projector]\n"
      "baseline_mm = 40\n"
      "pattern_seed = 0x7fffffffffffffff\n"
      "[photometry]\n"
      "bits_per_pixel = 8\n"
      "noise = false\n",
      "override.toml");
  ASSERT_TRUE(loaded) << loaded.error().message;
  SensorConfig expected;
  expected.max_depth_mm = 900.5;
  expected.camera.width = 320;
  expected.camera.height = 240;
  expected.camera.cx = 159.5;
  expected.camera.cy = 120.0;
  expected.projector.baseline_mm = 40.0;
  expected.projector.pattern_seed = 0x7fffffffffffffffull;
  expected.photometry.bits_per_pixel = 8;
  expected.photometry.noise = false;
  expect_config_eq(expected, *loaded);
}

TEST(ConfigOverride, DottedKeysAndInlineTablesAreTheSameTables) {
  Result<SensorConfig> loaded = load_text("camera.width = 800\nprojector = { dot_count = 1000 }\n", "dotted.toml");
  ASSERT_TRUE(loaded) << loaded.error().message;
  SensorConfig expected;
  expected.camera.width = 800;
  expected.projector.dot_count = 1000;
  expect_config_eq(expected, *loaded);
}

TEST(ConfigErrors, MissingFileIsAnIoError) {
  const auto path = scratch_dir() / "missing.toml";
  const Result<SensorConfig> loaded = load_sensor_config(path);
  ASSERT_FALSE(loaded);
  EXPECT_EQ(loaded.error().code, ErrorCode::kIo);
  EXPECT_NE(loaded.error().message.find("missing.toml"), std::string::npos) << loaded.error().message;
}

TEST(ConfigErrors, MalformedTomlGivesTheParsersLineAndColumn) {
  expect_refused(load_text("frame_rate_hz = 60.0\n[camera\nwidth = 1\n"), ErrorCode::kInvalidArgument,
                 {"bad.toml:2:", "not valid TOML"});
  expect_refused(load_text("\n\n[camera]\nwidth = 640\nwidth = 320\n"), ErrorCode::kInvalidArgument,
                 {"bad.toml:5:", "not valid TOML"});
  expect_refused(load_text("frame_rate_hz = = 3\n"), ErrorCode::kInvalidArgument, {"bad.toml:1:"});
}

TEST(ConfigErrors, UnknownTablesAndKeysAreNamed) {
  expect_refused(load_text("[lens]\nfocal_px = 500.0\n"), ErrorCode::kInvalidArgument,
                 {"bad.toml:1:", "[lens]: unknown table"});
  expect_refused(load_text("\n[camera]\nwidht = 640\n"), ErrorCode::kInvalidArgument,
                 {"bad.toml:3:1:", "camera.widht: unknown key", "width"});
  expect_refused(load_text("fps = 60\n"), ErrorCode::kInvalidArgument, {"bad.toml:1:1:", "fps: unknown key"});
  expect_refused(load_text("[camera.lens]\nf = 1.0\n"), ErrorCode::kInvalidArgument, {"camera.lens: unknown key"});
  // A key of one table in another.
  expect_refused(load_text("[projector]\nwidth = 640\n"), ErrorCode::kInvalidArgument,
                 {"projector.width: unknown key"});
}

TEST(ConfigErrors, WrongTypesAreNamed) {
  struct Case {
    std::string text;
    std::string key;
    std::string complaint;
  };
  const Case cases[] = {
      {"[camera]\nwidth = 640.0\n", "camera.width", "expected an integer, got a floating-point number"},
      {"[camera]\nfocal_px = \"554\"\n", "camera.focal_px", "expected a number, got a string"},
      {"[photometry]\nnoise = 1\n", "photometry.noise", "expected a boolean"},
      {"frame_rate_hz = true\n", "frame_rate_hz", "expected a number, got a boolean"},
      {"min_depth_mm = [200]\n", "min_depth_mm", "got an array"},
      {"camera = 3\n", "camera", "expected a table, got an integer"},
      {"[frame_rate_hz]\n", "frame_rate_hz", "got a table"},
      {"[projector]\npattern_seed = -1\n", "projector.pattern_seed", "must not be negative"},
      {"[projector]\ndot_count = 5000000000\n", "projector.dot_count", "does not fit in 32 bits"},
      {"reference_distance_mm = inf\n", "reference_distance_mm", "must be finite"},
      {"[photometry]\nalbedo = nan\n", "photometry.albedo", "must be finite"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text);
    expect_refused(load_text(c.text), ErrorCode::kInvalidArgument, {c.key + ": ", c.complaint});
  }
}

TEST(ConfigErrors, EveryKeyChecksItsType) {
  for (const std::string& key : kAllKeys) {
    SCOPED_TRACE(key);
    expect_refused(load_text(setting(key, "\"text\"")), ErrorCode::kInvalidArgument, {key + ": expected"});
  }
}

TEST(ConfigErrors, OutOfRangeValuesAreNamed) {
  struct Case {
    std::string key;
    std::string value;
  };
  const Case cases[] = {
      {"camera.width", "0"},
      {"camera.width", "1281"},
      {"camera.height", "0"},
      {"camera.height", "801"},
      {"camera.focal_px", "0"},
      {"camera.focal_px", "-554.26"},
      {"camera.cx", "-1"},
      {"camera.cy", "480"},
      {"projector.baseline_mm", "0"},
      {"projector.baseline_mm", "-25"},
      {"projector.focal_px", "0.0"},
      {"projector.dot_count", "0"},
      {"projector.dot_count", "20001"},
      {"projector.min_dot_spacing_px", "-1"},
      {"photometry.bits_per_pixel", "12"},
      {"photometry.bits_per_pixel", "0"},
      {"photometry.bits_per_pixel", "16"},
      {"photometry.spot_sigma_px", "0"},
      {"photometry.peak_electrons_300mm", "0"},
      {"photometry.ambient_electrons", "-1"},
      {"photometry.ambient_gradient", "1.5"},
      {"photometry.read_noise_electrons", "-0.5"},
      {"photometry.electrons_per_dn", "0"},
      {"photometry.albedo", "1.01"},
      {"frame_rate_hz", "0"},
      {"reference_distance_mm", "-400"},
      {"min_depth_mm", "0"},
      {"min_depth_mm", "700"},
      {"min_depth_mm", "800"},
      {"max_depth_mm", "200"},
      {"max_depth_mm", "100"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.key + " = " + c.value);
    expect_refused(load_text(setting(c.key, c.value)), ErrorCode::kOutOfRange, {"bad.toml:1:", c.key + " = "});
  }
  // The limits themselves are fine.
  for (const std::string& text : {setting("camera.width", "1280") + setting("camera.height", "800"),
                                  setting("projector.dot_count", "20000"), setting("projector.dot_count", "1"),
                                  setting("camera.width", "1") + setting("camera.height", "1") +
                                      setting("camera.cx", "0") + setting("camera.cy", "-0.5")}) {
    SCOPED_TRACE(text);
    const Result<SensorConfig> loaded = load_text(text, "fine.toml");
    EXPECT_TRUE(loaded) << loaded.error().message;
  }
}

TEST(ConfigErrors, BothDepthsSetAndCrossedNamesBoth) {
  expect_refused(load_text("min_depth_mm = 500\nmax_depth_mm = 400\n"), ErrorCode::kOutOfRange,
                 {"min_depth_mm", "max_depth_mm (400)"});
}

TEST(ConfigErrors, ADefaultThatNoLongerFitsIsNamedAsTheDefault) {
  // A smaller sensor without its principal point moved.
  expect_refused(load_text("[camera]\nwidth = 160\nheight = 120\n"), ErrorCode::kOutOfRange,
                 {"camera.cx = 319.5 (the default)", "camera.width 160"});
}

}  // namespace
}  // namespace sparseface
