#include "io/ply.h"

#include <bit>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>

#include "common/byte_codec.h"

namespace sparseface {
namespace {

using bytes::ByteReader;
using bytes::ByteWriter;

constexpr Rgb8 kNoisyColor = {230, 40, 40};
constexpr Rgb8 kOccluderColor = {40, 90, 230};
constexpr Rgb8 kPlainColor = {170, 170, 170};
// A header longer than this is not one of ours, nor a sane one.
constexpr std::size_t kMaxHeaderBytes = 64 * 1024;

Status write_file(const std::filesystem::path& path, std::span<const std::uint8_t> bytes) {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) return Error{ErrorCode::kIo, path.string() + ": cannot open for writing: " + std::strerror(errno)};
  file.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  file.close();
  if (!file) return Error{ErrorCode::kIo, path.string() + ": writing failed: " + std::strerror(errno)};
  return ok_status();
}

std::string header_text(std::size_t vertices, bool with_colors) {
  std::string h = "ply\nformat binary_little_endian 1.0\ncomment written by sparseface\n";
  h += "element vertex " + std::to_string(vertices) + "\n";
  h += "property float x\nproperty float y\nproperty float z\n";
  if (with_colors) h += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  h += "end_header\n";
  return h;
}

// Size in bytes of a PLY scalar type name, or 0 when it is not one.
std::size_t scalar_size(const std::string& type) {
  if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
  if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
  if (type == "int" || type == "uint" || type == "int32" || type == "uint32") return 4;
  if (type == "float" || type == "float32") return 4;
  if (type == "double" || type == "float64") return 8;
  return 0;
}

struct Coordinate {
  std::size_t offset = 0;  // within a vertex
  bool is_double = false;
};

struct VertexLayout {
  std::size_t count = 0;
  std::size_t stride = 0;
  std::size_t data_start = 0;  // file offset of the first vertex
  std::optional<Coordinate> xyz[3];
};

Result<VertexLayout> parse_header(const std::string& name, const std::string& bytes) {
  const auto corrupt = [&name](const std::string& what) { return Error{ErrorCode::kCorrupt, name + ": " + what}; };
  const auto unsupported = [&name](const std::string& what) {
    return Error{ErrorCode::kInvalidArgument, name + ": " + what};
  };
  if (bytes.compare(0, 4, "ply\n") != 0 && bytes.compare(0, 5, "ply\r\n") != 0) {
    return bytes.size() < 4 && std::string("ply\n").starts_with(bytes)
               ? Error{ErrorCode::kTruncated, name + ": file ends inside the PLY header"}
               : corrupt("not a PLY file (no \"ply\" line at byte 0)");
  }

  VertexLayout layout;
  bool have_format = false;
  int element_index = -1;  // which element the properties belong to; 0 = vertex
  std::size_t line_start = 0;
  for (int line_number = 1;; ++line_number) {
    const std::size_t line_end = bytes.find('\n', line_start);
    if (line_end == std::string::npos) {
      if (bytes.size() > kMaxHeaderBytes) return corrupt("no end_header in the first 64 KiB");
      return Error{ErrorCode::kTruncated, name + ": file ends inside the PLY header"};
    }
    std::string line = bytes.substr(line_start, line_end - line_start);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    line_start = line_end + 1;
    const std::string where = "header line " + std::to_string(line_number) + ": ";

    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (line_number == 1 || keyword == "comment" || keyword == "obj_info" || keyword.empty()) continue;
    if (keyword == "end_header") break;
    if (keyword == "format") {
      std::string format, version;
      words >> format >> version;
      if (format != "binary_little_endian") {
        return unsupported(where + "format " + format + " is not read, only binary_little_endian");
      }
      have_format = true;
    } else if (keyword == "element") {
      std::string element;
      long long count = -1;
      words >> element >> count;
      ++element_index;
      if (element_index == 0) {
        if (element != "vertex") return unsupported(where + "the first element is " + element + ", not vertex");
        if (!words || count < 0) return corrupt(where + "bad vertex count");
        layout.count = static_cast<std::size_t>(count);
      }
    } else if (keyword == "property") {
      if (element_index < 0) return corrupt(where + "property before any element");
      if (element_index > 0) continue;  // later elements are not read
      std::string type, property;
      words >> type >> property;
      if (type == "list") return unsupported(where + "list properties in vertex are not read");
      const std::size_t size = scalar_size(type);
      if (size == 0) return corrupt(where + "unknown property type " + type);
      const int axis = property == "x" ? 0 : property == "y" ? 1 : property == "z" ? 2 : -1;
      if (axis >= 0) {
        if (size == 1 || size == 2 || (size == 4 && type != "float" && type != "float32")) {
          return unsupported(where + property + " is " + type + ", only float or double are read");
        }
        layout.xyz[axis] = Coordinate{layout.stride, size == 8};
      }
      layout.stride += size;
    } else {
      return corrupt(where + "unknown keyword " + keyword);
    }
  }
  if (!have_format) return corrupt("no format line in the header");
  if (element_index < 0) return corrupt("no vertex element in the header");
  for (const auto& c : layout.xyz) {
    if (!c) return unsupported("vertex lacks an x, y or z property");
  }
  layout.data_start = line_start;
  return layout;
}

}  // namespace

Rgb8 point_flag_color(std::uint8_t point_flags) {
  if (point_flags & kPointOccluder) return kOccluderColor;
  if (point_flags & kPointNoisy) return kNoisyColor;
  return kPlainColor;
}

Status write_ply(const std::filesystem::path& path, std::span<const Eigen::Vector3f> points,
                 std::span<const Rgb8> colors) {
  if (!colors.empty() && colors.size() != points.size()) {
    return Error{ErrorCode::kInvalidArgument, path.string() + ": " + std::to_string(colors.size()) + " colours for " +
                                                  std::to_string(points.size()) + " points"};
  }
  const bool with_colors = !colors.empty();
  const std::string header = header_text(points.size(), with_colors);
  std::vector<std::uint8_t> bytes(header.begin(), header.end());
  bytes.reserve(bytes.size() + points.size() * (with_colors ? 15 : 12));
  ByteWriter w(bytes);
  for (std::size_t i = 0; i < points.size(); ++i) {
    w.f32(points[i].x());
    w.f32(points[i].y());
    w.f32(points[i].z());
    if (with_colors) w.bytes(colors[i]);
  }
  return write_file(path, bytes);
}

Status write_ply(const std::filesystem::path& path, const SparseFrame& frame) {
  if (frame.count > kSparseFrameCapacity) {
    return Error{ErrorCode::kInvalidArgument, path.string() + ": frame has " + std::to_string(frame.count) +
                                                  " points, capacity is " + std::to_string(kSparseFrameCapacity)};
  }
  std::vector<Eigen::Vector3f> points(frame.count);
  std::vector<Rgb8> colors(frame.count);
  for (std::uint32_t i = 0; i < frame.count; ++i) {
    points[i] = {frame.xyz[i][0], frame.xyz[i][1], frame.xyz[i][2]};
    colors[i] = point_flag_color(frame.point_flags[i]);
  }
  return write_ply(path, points, colors);
}

Result<std::vector<Eigen::Vector3f>> read_ply_points(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::ifstream file(path, std::ios::binary);
  if (!file) return Error{ErrorCode::kIo, name + ": cannot open for reading: " + std::strerror(errno)};
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) return Error{ErrorCode::kIo, name + ": cannot get the file size: " + ec.message()};
  std::string bytes(static_cast<std::size_t>(size), '\0');
  file.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (static_cast<std::uintmax_t>(file.gcount()) != size) {
    return Error{ErrorCode::kIo, name + ": reading failed: " + std::strerror(errno)};
  }

  Result<VertexLayout> parsed = parse_header(name, bytes);
  if (!parsed) return parsed.error();
  const VertexLayout& layout = *parsed;
  const std::size_t available = bytes.size() - layout.data_start;
  // Divide rather than multiply: a forged count must not overflow.
  if (layout.stride == 0 || layout.count > available / layout.stride) {
    return Error{ErrorCode::kTruncated, name + ": header promises " + std::to_string(layout.count) + " vertices of " +
                                            std::to_string(layout.stride) + " bytes after byte " +
                                            std::to_string(layout.data_start) + ", file has " +
                                            std::to_string(available) + " bytes there"};
  }

  const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data()) + layout.data_start;
  std::vector<Eigen::Vector3f> points(layout.count);
  for (std::size_t i = 0; i < layout.count; ++i) {
    const std::span<const std::uint8_t> vertex(data + i * layout.stride, layout.stride);
    for (int axis = 0; axis < 3; ++axis) {
      const Coordinate& c = *layout.xyz[axis];
      ByteReader in(vertex.subspan(c.offset));
      points[i][axis] = c.is_double ? static_cast<float>(in.f64()) : in.f32();
    }
  }
  return points;
}

}  // namespace sparseface
