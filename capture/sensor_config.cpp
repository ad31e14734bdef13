// load_sensor_config: a TOML file of overrides over SensorConfig's defaults.
// The file's tables and keys mirror the struct exactly ([camera] for
// CameraIntrinsics, [projector] for ProjectorConfig, [photometry] for
// PhotometryConfig, the rest at the top level), so a key is spelled as the
// field it sets. Strict on purpose: a misspelt key that silently kept its
// default would calibrate the wrong module.
#include "capture/sensor_config.h"

#include <toml++/toml.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <variant>

#include "frames/ir_frame.h"

namespace sparseface {
namespace {

// A key the file may set, and the field it sets.
struct Field {
  const char* name;
  std::variant<double*, std::uint32_t*, std::uint64_t*, bool*> target;
};

const char* type_name(toml::node_type type) {
  switch (type) {
    case toml::node_type::none: return "nothing";
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a floating-point number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
  }
  return "an unknown type";
}

// Shortest text that reads back as the same double.
std::string number_text(double v) {
  char text[32];
  const auto [end, ec] = std::to_chars(text, text + sizeof text, v);
  return ec == std::errc{} ? std::string(text, end) : std::to_string(v);
}

class Loader {
 public:
  explicit Loader(std::string file) : file_(std::move(file)) {}

  Status load(const toml::table& root, SensorConfig& config) {
    CameraIntrinsics& cam = config.camera;
    ProjectorConfig& proj = config.projector;
    PhotometryConfig& photo = config.photometry;
    const Field top[] = {
        {"frame_rate_hz", &config.frame_rate_hz},
        {"reference_distance_mm", &config.reference_distance_mm},
        {"min_depth_mm", &config.min_depth_mm},
        {"max_depth_mm", &config.max_depth_mm},
    };
    const Field camera[] = {
        {"width", &cam.width}, {"height", &cam.height}, {"focal_px", &cam.focal_px}, {"cx", &cam.cx}, {"cy", &cam.cy},
    };
    const Field projector[] = {
        {"baseline_mm", &proj.baseline_mm},
        {"focal_px", &proj.focal_px},
        {"dot_count", &proj.dot_count},
        {"pattern_seed", &proj.pattern_seed},
        {"min_dot_spacing_px", &proj.min_dot_spacing_px},
    };
    const Field photometry[] = {
        {"bits_per_pixel", &photo.bits_per_pixel},
        {"spot_sigma_px", &photo.spot_sigma_px},
        {"peak_electrons_300mm", &photo.peak_electrons_300mm},
        {"ambient_electrons", &photo.ambient_electrons},
        {"ambient_gradient", &photo.ambient_gradient},
        {"read_noise_electrons", &photo.read_noise_electrons},
        {"electrons_per_dn", &photo.electrons_per_dn},
        {"albedo", &photo.albedo},
        {"noise", &photo.noise},
    };
    struct Table {
      const char* name;
      std::span<const Field> fields;
    };
    const Table tables[] = {{"camera", camera}, {"projector", projector}, {"photometry", photometry}};

    for (auto&& [key, node] : root) {
      const std::string name(key.str());
      const Table* table = nullptr;
      for (const Table& t : tables) table = name == t.name ? &t : table;
      if (table) {
        const toml::table* sub = node.as_table();
        if (!sub) return fail(node.source(), name, std::string("expected a table, got ") + type_name(node.type()));
        for (auto&& [sub_key, sub_node] : *sub) {
          if (Status s = read(table->fields, name + ".", sub_key, sub_node); !s) return s;
        }
      } else if (Status s = read(top, "", key, node); !s) {
        return s;
      }
    }
    return check(config);
  }

 private:
  Status read(std::span<const Field> fields, const std::string& prefix, const toml::key& key, const toml::node& node) {
    const std::string name = prefix + std::string(key.str());
    const Field* field = nullptr;
    for (const Field& f : fields) field = key.str() == f.name ? &f : field;
    if (!field) {
      std::string known;
      for (const Field& f : fields) known += std::string(known.empty() ? "" : ", ") + f.name;
      if (prefix.empty()) known += ", and the tables [camera], [projector], [photometry]";
      if (node.is_table() && prefix.empty()) {
        return fail(key.source(), "[" + name + "]", "unknown table (known here: " + known + ")");
      }
      return fail(key.source(), name, "unknown key (known here: " + known + ")");
    }
    seen_[name] = node.source();
    return std::visit([&](auto* target) { return set(node, name, *target); }, field->target);
  }

  Status set(const toml::node& node, const std::string& name, double& out) {
    if (const auto* v = node.as_floating_point()) {
      out = v->get();
    } else if (const auto* i = node.as_integer()) {
      out = static_cast<double>(i->get());
    } else {
      return wrong_type(node, name, "a number");
    }
    if (!std::isfinite(out)) return fail(node.source(), name, "must be finite, got " + number_text(out));
    return ok_status();
  }

  Status set(const toml::node& node, const std::string& name, std::uint32_t& out) {
    std::uint64_t wide = 0;
    if (Status s = set(node, name, wide); !s) return s;
    if (wide > std::numeric_limits<std::uint32_t>::max()) {
      return fail(node.source(), name, std::to_string(wide) + " does not fit in 32 bits");
    }
    out = static_cast<std::uint32_t>(wide);
    return ok_status();
  }

  Status set(const toml::node& node, const std::string& name, std::uint64_t& out) {
    const auto* i = node.as_integer();
    if (!i) return wrong_type(node, name, "an integer");
    if (i->get() < 0) return fail(node.source(), name, "must not be negative, got " + std::to_string(i->get()));
    out = static_cast<std::uint64_t>(i->get());
    return ok_status();
  }

  Status set(const toml::node& node, const std::string& name, bool& out) {
    const auto* b = node.as_boolean();
    if (!b) return wrong_type(node, name, "a boolean (true or false)");
    out = b->get();
    return ok_status();
  }

  Error wrong_type(const toml::node& node, const std::string& name, const char* expected) const {
    return fail(node.source(), name, std::string("expected ") + expected + ", got " + type_name(node.type()));
  }

  // The values after every override: each key within its range, and the
  // keys that bound each other consistent.
  Status check(const SensorConfig& c) const {
    const CameraIntrinsics& cam = c.camera;
    const ProjectorConfig& proj = c.projector;
    const PhotometryConfig& photo = c.photometry;
    const std::string max_w = std::to_string(kIrFrameMaxWidth), max_h = std::to_string(kIrFrameMaxHeight);
    if (cam.width == 0 || cam.width > kIrFrameMaxWidth) {
      return range("camera.width", std::to_string(cam.width), "must be 1 to " + max_w + " (the IR frame capacity)");
    }
    if (cam.height == 0 || cam.height > kIrFrameMaxHeight) {
      return range("camera.height", std::to_string(cam.height), "must be 1 to " + max_h + " (the IR frame capacity)");
    }
    if (!(cam.focal_px > 0)) return range("camera.focal_px", number_text(cam.focal_px), "must be positive");
    // Pixel (0, 0) is the centre of the top-left pixel: the image spans
    // [-0.5, width - 0.5].
    if (cam.cx < -0.5 || cam.cx > cam.width - 0.5) {
      return range("camera.cx", number_text(cam.cx),
                   "must lie in the image, -0.5 to " + number_text(cam.width - 0.5) + " for camera.width " +
                       std::to_string(cam.width));
    }
    if (cam.cy < -0.5 || cam.cy > cam.height - 0.5) {
      return range("camera.cy", number_text(cam.cy),
                   "must lie in the image, -0.5 to " + number_text(cam.height - 0.5) + " for camera.height " +
                       std::to_string(cam.height));
    }
    if (!(proj.baseline_mm > 0)) {
      return range("projector.baseline_mm", number_text(proj.baseline_mm), "must be positive");
    }
    if (!(proj.focal_px > 0)) return range("projector.focal_px", number_text(proj.focal_px), "must be positive");
    if (proj.dot_count == 0 || proj.dot_count > 20000) {
      return range("projector.dot_count", std::to_string(proj.dot_count), "must be 1 to 20000");
    }
    if (proj.min_dot_spacing_px < 0) {
      return range("projector.min_dot_spacing_px", number_text(proj.min_dot_spacing_px), "must not be negative");
    }
    if (photo.bits_per_pixel != 8 && photo.bits_per_pixel != 10) {
      return range("photometry.bits_per_pixel", std::to_string(photo.bits_per_pixel), "must be 8 or 10");
    }
    if (!(photo.spot_sigma_px > 0)) {
      return range("photometry.spot_sigma_px", number_text(photo.spot_sigma_px), "must be positive");
    }
    if (!(photo.peak_electrons_300mm > 0)) {
      return range("photometry.peak_electrons_300mm", number_text(photo.peak_electrons_300mm), "must be positive");
    }
    if (photo.ambient_electrons < 0) {
      return range("photometry.ambient_electrons", number_text(photo.ambient_electrons), "must not be negative");
    }
    if (photo.ambient_gradient < 0 || photo.ambient_gradient > 1) {
      return range("photometry.ambient_gradient", number_text(photo.ambient_gradient), "must be 0 to 1");
    }
    if (photo.read_noise_electrons < 0) {
      return range("photometry.read_noise_electrons", number_text(photo.read_noise_electrons), "must not be negative");
    }
    if (!(photo.electrons_per_dn > 0)) {
      return range("photometry.electrons_per_dn", number_text(photo.electrons_per_dn), "must be positive");
    }
    if (photo.albedo < 0 || photo.albedo > 1) {
      return range("photometry.albedo", number_text(photo.albedo), "must be 0 to 1");
    }
    if (!(c.frame_rate_hz > 0)) return range("frame_rate_hz", number_text(c.frame_rate_hz), "must be positive");
    if (!(c.reference_distance_mm > 0)) {
      return range("reference_distance_mm", number_text(c.reference_distance_mm), "must be positive");
    }
    if (!(c.min_depth_mm > 0)) return range("min_depth_mm", number_text(c.min_depth_mm), "must be positive");
    if (c.min_depth_mm >= c.max_depth_mm) {
      // Blame the key the file set; with both set (or neither), the first.
      const bool max_set = seen_.count("max_depth_mm") && !seen_.count("min_depth_mm");
      return range(max_set ? "max_depth_mm" : "min_depth_mm", number_text(max_set ? c.max_depth_mm : c.min_depth_mm),
                   "min_depth_mm (" + number_text(c.min_depth_mm) + ") must be less than max_depth_mm (" +
                       number_text(c.max_depth_mm) + ")");
    }
    return ok_status();
  }

  // An out-of-range value, placed where the file set it, or marked as the
  // default when the file did not set it.
  Error range(const std::string& name, const std::string& value, const std::string& rule) const {
    const auto seen = seen_.find(name);
    if (seen == seen_.end()) {
      return Error{ErrorCode::kOutOfRange, file_ + ": " + name + " = " + value + " (the default): " + rule};
    }
    return Error{ErrorCode::kOutOfRange, place(seen->second) + name + " = " + value + ": " + rule};
  }

  Error fail(const toml::source_region& where, const std::string& name, const std::string& what) const {
    return Error{ErrorCode::kInvalidArgument, place(where) + name + ": " + what};
  }

  std::string place(const toml::source_region& where) const {
    return file_ + ":" + std::to_string(where.begin.line) + ":" + std::to_string(where.begin.column) + ": ";
  }

  std::string file_;
  std::map<std::string, toml::source_region> seen_;  // keys the file set, and where
};

}  // namespace

Result<SensorConfig> load_sensor_config(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{ErrorCode::kIo, file + ": cannot open for reading: " + std::strerror(errno)};
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return Error{ErrorCode::kIo, file + ": reading failed: " + std::strerror(errno)};

  toml::table root;
  try {
    root = toml::parse(text.str(), file);
  } catch (const toml::parse_error& e) {
    const toml::source_position at = e.source().begin;
    return Error{ErrorCode::kInvalidArgument, file + ":" + std::to_string(at.line) + ":" + std::to_string(at.column) +
                                                  ": not valid TOML: " + std::string(e.description())};
  }
  SensorConfig config;
  if (Status s = Loader(file).load(root, config); !s) return s.error();
  return config;
}

}  // namespace sparseface
