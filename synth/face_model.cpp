#include "synth/face_model.h"

#include <sodium.h>

#include <bit>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

#ifndef SPARSEFACE_DEFAULT_FACEMODEL
#define SPARSEFACE_DEFAULT_FACEMODEL "../shared/facemodel"
#endif

namespace sparseface {
namespace {

constexpr const char* kFormat = "ict-face-light-v1";

Error model_error(ErrorCode code, const std::filesystem::path& file, const std::string& what) {
  return Error{code, "face model " + file.string() + ": " + what};
}

std::string hex(const unsigned char* bytes, std::size_t n) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (std::size_t i = 0; i < n; ++i) {
    out += digits[bytes[i] >> 4];
    out += digits[bytes[i] & 15];
  }
  return out;
}

template <typename T>
void copy_block(const std::vector<unsigned char>& bytes, std::size_t offset, std::vector<T>& out, std::size_t count) {
  out.resize(count);
  std::memcpy(out.data(), bytes.data() + offset, count * sizeof(T));
}

Result<VertexRange> read_range(const nlohmann::json& regions, const char* name, std::uint32_t vertices,
                               const std::filesystem::path& file) {
  if (!regions.contains(name) || !regions[name].is_array() || regions[name].size() != 2) {
    return model_error(ErrorCode::kCorrupt, file, std::string("region '") + name + "' missing");
  }
  VertexRange r{regions[name][0].get<std::uint32_t>(), regions[name][1].get<std::uint32_t>()};
  if (r.begin >= r.end || r.end > vertices) {
    return model_error(ErrorCode::kCorrupt, file, std::string("region '") + name + "' out of range");
  }
  return r;
}

}  // namespace

std::optional<std::uint32_t> FaceModel::expression_index(const std::string& name) const {
  for (std::uint32_t i = 0; i < expression_names.size(); ++i) {
    if (expression_names[i] == name) return i;
  }
  return std::nullopt;
}

std::filesystem::path resolve_facemodel_dir(const std::optional<std::filesystem::path>& explicit_dir) {
  if (explicit_dir && !explicit_dir->empty()) return *explicit_dir;
  if (const char* env = std::getenv("SPARSEFACE_FACEMODEL"); env != nullptr && *env != '\0') return env;
  return SPARSEFACE_DEFAULT_FACEMODEL;
}

Result<FaceModel> load_face_model(const std::filesystem::path& dir) {
  const std::filesystem::path json_path = dir / "ict_face_light.json";
  const std::filesystem::path bin_path = dir / "ict_face_light.bin";

  std::ifstream json_file(json_path);
  if (!json_file)
    return model_error(ErrorCode::kIo, json_path, "cannot open (set --facemodel or SPARSEFACE_FACEMODEL)");
  nlohmann::json meta;
  try {
    meta = nlohmann::json::parse(json_file);
  } catch (const nlohmann::json::exception& e) {
    return model_error(ErrorCode::kCorrupt, json_path, std::string("not valid JSON: ") + e.what());
  }

  FaceModel m;
  std::size_t offsets[4];
  try {
    if (meta.value("format", "") != kFormat) {
      return model_error(ErrorCode::kVersion, json_path, std::string("format is not ") + kFormat);
    }
    m.vertex_count = meta.at("vertex_count").get<std::uint32_t>();
    m.triangle_count = meta.at("triangle_count").get<std::uint32_t>();
    m.identity_modes = meta.at("identity_modes").get<std::uint32_t>();
    m.expression_names = meta.at("expression_names").get<std::vector<std::string>>();
    m.expression_count = static_cast<std::uint32_t>(m.expression_names.size());
    const auto& o = meta.at("byte_offsets");
    offsets[0] = o.at("neutral").get<std::size_t>();
    offsets[1] = o.at("triangles").get<std::size_t>();
    offsets[2] = o.at("identity").get<std::size_t>();
    offsets[3] = o.at("expression").get<std::size_t>();
    m.nose_tip = meta.at("nose_tip").get<std::uint32_t>();
    const auto landmarks = meta.at("landmarks68").get<std::vector<std::uint32_t>>();
    if (landmarks.size() != 68) return model_error(ErrorCode::kCorrupt, json_path, "landmarks68 must have 68 entries");
    std::copy(landmarks.begin(), landmarks.end(), m.landmarks68.begin());
    m.sha256 = meta.at("sha256").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    return model_error(ErrorCode::kCorrupt, json_path, std::string("missing or malformed field: ") + e.what());
  }
  const auto& regions = meta["regions"];
  for (auto [range, name] :
       {std::pair{&m.face, "face"}, std::pair{&m.head_neck, "head_neck"}, std::pair{&m.eyeball_left, "eyeball_left"},
        std::pair{&m.eyeball_right, "eyeball_right"}}) {
    auto r = read_range(regions, name, m.vertex_count, json_path);
    if (!r) return r.error();
    *range = *r;
  }
  if (m.nose_tip >= m.vertex_count) return model_error(ErrorCode::kCorrupt, json_path, "nose_tip out of range");

  const std::size_t V = m.vertex_count, T = m.triangle_count, K = m.identity_modes, E = m.expression_count;
  const std::size_t sizes[4] = {12 * V, 12 * T, 12 * V * K, 12 * V * E};
  const std::size_t expected_size = sizes[0] + sizes[1] + sizes[2] + sizes[3];

  std::ifstream bin(bin_path, std::ios::binary | std::ios::ate);
  if (!bin) return model_error(ErrorCode::kIo, bin_path, "cannot open");
  const auto actual_size = static_cast<std::size_t>(bin.tellg());
  if (actual_size != expected_size) {
    return model_error(
        actual_size < expected_size ? ErrorCode::kTruncated : ErrorCode::kCorrupt, bin_path,
        "size " + std::to_string(actual_size) + " bytes, the JSON describes " + std::to_string(expected_size));
  }
  for (int b = 0; b < 4; ++b) {
    if (offsets[b] + sizes[b] > actual_size) {
      return model_error(ErrorCode::kCorrupt, json_path, "byte offset of block " + std::to_string(b) + " past the end");
    }
  }
  std::vector<unsigned char> bytes(actual_size);
  bin.seekg(0);
  if (!bin.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(actual_size))) {
    return model_error(ErrorCode::kIo, bin_path, "read failed");
  }

  if (sodium_init() < 0) return model_error(ErrorCode::kIo, bin_path, "libsodium failed to initialise");
  unsigned char digest[crypto_hash_sha256_BYTES];
  crypto_hash_sha256(digest, bytes.data(), bytes.size());
  const std::string actual_hash = hex(digest, sizeof digest);
  if (actual_hash != m.sha256) {
    return model_error(ErrorCode::kCorrupt, bin_path,
                       "SHA-256 " + actual_hash + " does not match the JSON's " + m.sha256);
  }

  // The .bin is little-endian; so is every target this project builds for.
  static_assert(std::endian::native == std::endian::little);
  copy_block(bytes, offsets[0], m.neutral, 3 * V);
  copy_block(bytes, offsets[1], m.triangles, 3 * T);
  copy_block(bytes, offsets[2], m.identity, 3 * V * K);
  copy_block(bytes, offsets[3], m.expression, 3 * V * E);
  for (std::uint32_t index : m.triangles) {
    if (index >= V) return model_error(ErrorCode::kCorrupt, bin_path, "triangle index out of range");
  }
  return m;
}

}  // namespace sparseface
