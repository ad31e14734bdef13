#include "nn/model_file.h"

#include <algorithm>
#include <array>
#include <fstream>
#include <iterator>
#include <system_error>

#include "common/byte_codec.h"
#include "common/crc32.h"

namespace sparseface::nn {
namespace {

using bytes::ByteReader;
using bytes::ByteWriter;
using bytes::crc32_of;

constexpr std::array<std::uint8_t, 8> kMagic = {'S', 'P', 'F', 'N', 'N', 'E', 'T', '\0'};
// magic[8], version u32, section count u32, crc u32 of the 16 bytes before it.
constexpr std::size_t kHeaderBytes = 20;
// tag u32, length u32, crc u32 of those 8 bytes; then payload; then crc u32 of the payload.
constexpr std::size_t kSectionHeadBytes = 12;
constexpr std::uint32_t kMaxSectionBytes = 1u << 30;

constexpr std::uint32_t tag(char a, char b, char c, char d) {
  return std::uint32_t(std::uint8_t(a)) | std::uint32_t(std::uint8_t(b)) << 8 | std::uint32_t(std::uint8_t(c)) << 16 |
         std::uint32_t(std::uint8_t(d)) << 24;
}
constexpr std::uint32_t kGraphTag = tag('G', 'R', 'P', 'H');
constexpr std::uint32_t kWeightsTag = tag('W', 'G', 'H', 'T');
constexpr std::uint32_t kInt8Tag = tag('Q', 'I', 'N', '8');

constexpr std::uint32_t kMaxTensors = 1u << 16;
constexpr std::uint32_t kMaxLayers = 1u << 16;

void put_section(std::vector<std::uint8_t>& out, std::uint32_t section_tag, const std::vector<std::uint8_t>& payload) {
  std::vector<std::uint8_t> head;
  ByteWriter w(head);
  w.u32(section_tag);
  w.u32(static_cast<std::uint32_t>(payload.size()));
  w.u32(crc32_of(head));
  out.insert(out.end(), head.begin(), head.end());
  out.insert(out.end(), payload.begin(), payload.end());
  std::vector<std::uint8_t> crc;
  ByteWriter(crc).u32(crc32_of(payload));
  out.insert(out.end(), crc.begin(), crc.end());
}

std::vector<std::uint8_t> encode_graph(const Model& m) {
  std::vector<std::uint8_t> out;
  ByteWriter w(out);
  w.u32(static_cast<std::uint32_t>(m.tensors.size()));
  for (const TensorShape& t : m.tensors) {
    w.u32(t.c);
    w.u32(t.h);
    w.u32(t.w);
  }
  w.u32(static_cast<std::uint32_t>(m.layers.size()));
  for (const Layer& l : m.layers) {
    w.u32(static_cast<std::uint32_t>(l.kind));
    w.u32(static_cast<std::uint32_t>(l.inputs.size()));
    for (std::uint32_t t : l.inputs) w.u32(t);
    w.u32(l.output);
    const Window& k = l.window;
    for (std::uint32_t v : {k.kernel_h, k.kernel_w, k.stride_h, k.stride_w, k.pad_top, k.pad_left, k.pad_bottom,
                            k.pad_right, k.dilation_h, k.dilation_w})
      w.u32(v);
    w.u32((l.relu ? 1u : 0u) | (l.count_include_pad ? 2u : 0u));
    w.f32(l.eps);
    w.u64(l.weight_offset);
    w.u64(l.weight_count);
    w.u64(l.bias_offset);
    w.u64(l.bias_count);
  }
  w.u32(static_cast<std::uint32_t>(m.outputs.size()));
  for (std::uint32_t t : m.outputs) w.u32(t);
  return out;
}

std::vector<std::uint8_t> encode_weights(const Model& m) {
  std::vector<std::uint8_t> out;
  out.reserve(8 + 4 * m.weights.size());
  ByteWriter w(out);
  w.u64(m.weights.size());
  for (float v : m.weights) w.f32(v);
  return out;
}

std::vector<std::uint8_t> encode_int8(const QuantParams& q, std::uint32_t version) {
  std::vector<std::uint8_t> out;
  ByteWriter w(out);
  w.u32(static_cast<std::uint32_t>(q.tensors.size()));
  for (const TensorQuant& t : q.tensors) {
    w.f32(t.scale);
    w.u32(static_cast<std::uint32_t>(t.zero_point));
    if (version >= 2) w.u32(static_cast<std::uint32_t>(t.max_code));
  }
  w.u32(static_cast<std::uint32_t>(q.weight_scales.size()));
  for (const std::vector<float>& scales : q.weight_scales) {
    w.u32(static_cast<std::uint32_t>(scales.size()));
    for (float s : scales) w.f32(s);
  }
  return out;
}

Error corrupt(const std::string& name, const std::string& what) {
  return Error{ErrorCode::kCorrupt, name + ": " + what};
}

Status decode_graph(std::span<const std::uint8_t> bytes, const std::string& name, Model& m) {
  ByteReader r(bytes);
  const std::uint32_t tensor_count = r.u32();
  if (!r.ok() || tensor_count == 0 || tensor_count > kMaxTensors)
    return corrupt(name, "graph: impossible tensor count");
  m.tensors.resize(tensor_count);
  for (TensorShape& t : m.tensors) {
    t.c = r.u32();
    t.h = r.u32();
    t.w = r.u32();
  }
  const std::uint32_t layer_count = r.u32();
  if (!r.ok() || layer_count == 0 || layer_count > kMaxLayers) return corrupt(name, "graph: impossible layer count");
  m.layers.resize(layer_count);
  for (Layer& l : m.layers) {
    l.kind = static_cast<LayerKind>(r.u32());
    const std::uint32_t inputs = r.u32();
    if (!r.ok() || inputs == 0 || inputs > 2) return corrupt(name, "graph: impossible input count");
    l.inputs.resize(inputs);
    for (std::uint32_t& t : l.inputs) t = r.u32();
    l.output = r.u32();
    Window& k = l.window;
    for (std::uint32_t* v : {&k.kernel_h, &k.kernel_w, &k.stride_h, &k.stride_w, &k.pad_top, &k.pad_left, &k.pad_bottom,
                             &k.pad_right, &k.dilation_h, &k.dilation_w})
      *v = r.u32();
    const std::uint32_t flags = r.u32();
    if (flags > 3) return corrupt(name, "graph: unknown layer flags");
    l.relu = (flags & 1u) != 0;
    l.count_include_pad = (flags & 2u) != 0;
    l.eps = r.f32();
    l.weight_offset = r.u64();
    l.weight_count = r.u64();
    l.bias_offset = r.u64();
    l.bias_count = r.u64();
    if (!r.ok()) return corrupt(name, "graph section too short for its layers");
  }
  const std::uint32_t output_count = r.u32();
  if (!r.ok() || output_count == 0 || output_count > tensor_count)
    return corrupt(name, "graph: impossible output count");
  m.outputs.resize(output_count);
  for (std::uint32_t& t : m.outputs) t = r.u32();
  if (!r.ok()) return corrupt(name, "graph section too short for its outputs");
  if (r.remaining() != 0) return corrupt(name, "graph section has bytes after its outputs");
  return ok_status();
}

Status decode_weights(std::span<const std::uint8_t> bytes, const std::string& name, Model& m) {
  ByteReader r(bytes);
  const std::uint64_t count = r.u64();
  if (!r.ok() || count != (bytes.size() - 8) / 4 || (bytes.size() - 8) % 4 != 0)
    return corrupt(name, "weights: count does not match the section length");
  m.weights.resize(count);
  for (float& v : m.weights) v = r.f32();
  return ok_status();
}

Status decode_int8(std::span<const std::uint8_t> bytes, std::uint32_t version, const std::string& name, Model& m) {
  ByteReader r(bytes);
  QuantParams q;
  const std::uint32_t tensor_count = r.u32();
  if (!r.ok() || tensor_count > kMaxTensors) return corrupt(name, "int8: impossible tensor count");
  q.tensors.resize(tensor_count);
  for (TensorQuant& t : q.tensors) {
    t.scale = r.f32();
    // Read as u32 and range-checked by validate_model; a huge value must not wrap into range.
    const auto code = [](std::uint32_t v) { return static_cast<std::int32_t>(std::min<std::uint32_t>(v, 1u << 20)); };
    t.zero_point = code(r.u32());
    t.max_code = version >= 2 ? code(r.u32()) : 255;
  }
  const std::uint32_t layer_count = r.u32();
  if (!r.ok() || layer_count > kMaxLayers) return corrupt(name, "int8: impossible layer count");
  q.weight_scales.resize(layer_count);
  for (std::vector<float>& scales : q.weight_scales) {
    const std::uint32_t n = r.u32();
    if (!r.ok() || n > r.remaining() / 4) return corrupt(name, "int8: impossible scale count");
    scales.resize(n);
    for (float& s : scales) s = r.f32();
  }
  if (!r.ok()) return corrupt(name, "int8 section too short");
  if (r.remaining() != 0) return corrupt(name, "int8 section has bytes after its scales");
  m.quant = std::move(q);
  return ok_status();
}

}  // namespace

std::uint32_t format_version_for(const Model& model) {
  if (model.quant) {
    for (const TensorQuant& t : model.quant->tensors)
      if (t.max_code != 255) return 2;
  }
  return 1;
}

Result<std::vector<std::uint8_t>> encode_model(const Model& model) {
  if (Status s = validate_model(model); !s) return Error{ErrorCode::kInvalidArgument, s.error().message};
  const std::uint32_t version = format_version_for(model);
  std::vector<std::uint8_t> out(kMagic.begin(), kMagic.end());
  ByteWriter w(out);
  w.u32(version);
  w.u32(model.quant ? 3u : 2u);
  w.u32(crc32_of(out));
  const std::vector<std::uint8_t> graph = encode_graph(model);
  const std::vector<std::uint8_t> weights = encode_weights(model);
  if (graph.size() > kMaxSectionBytes || weights.size() > kMaxSectionBytes)
    return Error{ErrorCode::kInvalidArgument, "model too large for the format (1 GiB per section)"};
  put_section(out, kGraphTag, graph);
  put_section(out, kWeightsTag, weights);
  if (model.quant) put_section(out, kInt8Tag, encode_int8(*model.quant, version));
  return out;
}

Result<Model> decode_model(std::span<const std::uint8_t> bytes, const std::string& name) {
  if (bytes.size() < kMagic.size()) return Error{ErrorCode::kTruncated, name + ": shorter than a model header"};
  for (std::size_t i = 0; i < kMagic.size(); ++i)
    if (bytes[i] != kMagic[i]) return corrupt(name, "not a sparseface model file (bad magic)");
  if (bytes.size() < kHeaderBytes) return Error{ErrorCode::kTruncated, name + ": shorter than a model header"};
  ByteReader header(bytes.subspan(kMagic.size(), kHeaderBytes - kMagic.size()));
  const std::uint32_t version = header.u32();
  const std::uint32_t sections = header.u32();
  const std::uint32_t header_crc = header.u32();
  if (version < 1 || version > kModelFormatVersion)
    return Error{ErrorCode::kVersion, name + ": model format version " + std::to_string(version) +
                                          ", this build reads versions 1 to " + std::to_string(kModelFormatVersion)};
  if (header_crc != crc32_of(bytes.first(16))) return corrupt(name, "header checksum mismatch");
  if (sections != 2 && sections != 3) return corrupt(name, "impossible section count");

  Model model;
  std::size_t at = kHeaderBytes;
  const std::uint32_t expected_tags[3] = {kGraphTag, kWeightsTag, kInt8Tag};
  for (std::uint32_t s = 0; s < sections; ++s) {
    const std::string where = "section " + std::to_string(s) + " at byte " + std::to_string(at);
    if (bytes.size() - at < kSectionHeadBytes)
      return Error{ErrorCode::kTruncated, name + ": file ends before " + where};
    ByteReader head(bytes.subspan(at, kSectionHeadBytes));
    const std::uint32_t section_tag = head.u32();
    const std::uint32_t length = head.u32();
    const std::uint32_t head_crc = head.u32();
    if (head_crc != crc32_of(bytes.subspan(at, 8))) return corrupt(name, where + ": section header checksum mismatch");
    if (section_tag != expected_tags[s]) return corrupt(name, where + ": unexpected section");
    if (length > kMaxSectionBytes) return corrupt(name, where + ": impossible length");
    at += kSectionHeadBytes;
    if (bytes.size() - at < std::size_t{length} + 4)
      return Error{ErrorCode::kTruncated, name + ": file ends inside " + where};
    const std::span<const std::uint8_t> payload = bytes.subspan(at, length);
    ByteReader tail(bytes.subspan(at + length, 4));
    if (tail.u32() != crc32_of(payload)) return corrupt(name, where + ": payload checksum mismatch");
    at += std::size_t{length} + 4;
    Status decoded = section_tag == kGraphTag     ? decode_graph(payload, name, model)
                     : section_tag == kWeightsTag ? decode_weights(payload, name, model)
                                                  : decode_int8(payload, version, name, model);
    if (!decoded) return decoded.error();
  }
  if (at != bytes.size()) return corrupt(name, "bytes after the last section");
  if (Status s = validate_model(model); !s) return corrupt(name, s.error().message);
  return model;
}

Status write_model(const std::filesystem::path& path, const Model& model) {
  Result<std::vector<std::uint8_t>> bytes = encode_model(model);
  if (!bytes) return bytes.error();
  std::filesystem::path partial = path;
  partial += ".partial";
  {
    std::ofstream file(partial, std::ios::binary | std::ios::trunc);
    if (!file) return Error{ErrorCode::kIo, "cannot write " + partial.string()};
    file.write(reinterpret_cast<const char*>(bytes->data()), static_cast<std::streamsize>(bytes->size()));
    if (!file.flush()) return Error{ErrorCode::kIo, "write failed: " + partial.string()};
  }
  std::error_code ec;
  std::filesystem::rename(partial, path, ec);
  if (ec) return Error{ErrorCode::kIo, "cannot rename " + partial.string() + ": " + ec.message()};
  return ok_status();
}

Result<Model> read_model(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) return Error{ErrorCode::kIo, "cannot open model file " + path.string()};
  const std::vector<std::uint8_t> bytes{std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>()};
  if (file.bad()) return Error{ErrorCode::kIo, "read failed: " + path.string()};
  return decode_model(bytes, path.string());
}

}  // namespace sparseface::nn
