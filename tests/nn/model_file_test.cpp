// Model files: what is written reads back equal; every cut is truncation,
// every flipped bit corruption (or, in the version field, an unknown
// version); a well-framed file with an inconsistent graph is refused.
#include <gtest/gtest.h>
#include <zlib.h>

#include "nn/model_file.h"
#include "nn_test_support.h"

namespace sparseface::nn {
namespace {

using test::every_layer_model;
using test::read_bytes;
using test::scratch_dir;

constexpr std::size_t kHeaderBytes = 20;

std::vector<std::uint8_t> encoded(const Model& m) {
  Result<std::vector<std::uint8_t>> bytes = encode_model(m);
  EXPECT_TRUE(bytes) << bytes.error().message;
  return bytes ? *bytes : std::vector<std::uint8_t>{};
}

std::uint32_t u32_at(const std::vector<std::uint8_t>& bytes, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t{bytes[at + i]} << (8 * i);
  return v;
}

// Sets a u32 of the graph section's payload and makes its checksum right
// again, so that only the content, not the framing, is wrong.
std::vector<std::uint8_t> with_graph_u32(std::vector<std::uint8_t> bytes, std::size_t payload_at, std::uint32_t v) {
  constexpr std::size_t kPayload = kHeaderBytes + 12;
  const std::size_t length = u32_at(bytes, kHeaderBytes + 4);
  for (int i = 0; i < 4; ++i) bytes[kPayload + payload_at + i] = static_cast<std::uint8_t>(v >> (8 * i));
  const auto crc = static_cast<std::uint32_t>(
      crc32(crc32(0L, Z_NULL, 0), bytes.data() + kPayload, static_cast<uInt>(length)));
  for (int i = 0; i < 4; ++i) bytes[kPayload + length + i] = static_cast<std::uint8_t>(crc >> (8 * i));
  return bytes;
}

TEST(ModelFile, RoundTripsWithAndWithoutInt8Section) {
  Model m = every_layer_model();
  ASSERT_TRUE(validate_model(m)) << validate_model(m).error().message;
  const std::filesystem::path path = scratch_dir() / "m.sfnn";
  ASSERT_TRUE(write_model(path, m));
  Result<Model> back = read_model(path);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(*back, m);
  EXPECT_FALSE(back->quant.has_value());
  m.quant = test::some_quant(m);
  ASSERT_TRUE(write_model(path, m));
  back = read_model(path);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(*back, m);
  EXPECT_FALSE(std::filesystem::exists(scratch_dir() / "m.sfnn.partial"));
}

TEST(ModelFile, SameModelSameBytes) {
  EXPECT_EQ(encoded(every_layer_model(3)), encoded(every_layer_model(3)));
  EXPECT_NE(encoded(every_layer_model(3)), encoded(every_layer_model(4)));
}

TEST(ModelFile, EveryCutIsTruncation) {
  Model m = every_layer_model();
  m.quant = test::some_quant(m);
  const std::vector<std::uint8_t> whole = encoded(m);
  for (std::size_t cut = 0; cut < whole.size(); ++cut) {
    Result<Model> r = decode_model(std::span(whole).first(cut), "cut.sfnn");
    ASSERT_FALSE(r) << "cut at " << cut;
    ASSERT_EQ(r.error().code, ErrorCode::kTruncated) << "cut at " << cut << ": " << r.error().message;
    ASSERT_NE(r.error().message.find("cut.sfnn"), std::string::npos);
  }
}

TEST(ModelFile, EveryFlippedBitIsCorruptOrWrongVersion) {
  Model m = every_layer_model();
  m.quant = test::some_quant(m);
  const std::vector<std::uint8_t> whole = encoded(m);
  for (std::size_t at = 0; at < whole.size(); ++at) {
    for (int bit = 0; bit < 8; ++bit) {
      std::vector<std::uint8_t> bytes = whole;
      bytes[at] ^= static_cast<std::uint8_t>(1u << bit);
      Result<Model> r = decode_model(bytes, "flip.sfnn");
      ASSERT_FALSE(r) << "byte " << at << " bit " << bit;
      const ErrorCode want = at >= 8 && at < 12 ? ErrorCode::kVersion : ErrorCode::kCorrupt;
      ASSERT_EQ(r.error().code, want) << "byte " << at << " bit " << bit << ": " << r.error().message;
    }
  }
}

TEST(ModelFile, TrailingBytesAreCorrupt) {
  std::vector<std::uint8_t> bytes = encoded(every_layer_model());
  bytes.push_back(0);
  Result<Model> r = decode_model(bytes, "long.sfnn");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
}

TEST(ModelFile, WellFramedButInconsistentGraphIsCorrupt) {
  const Model good = every_layer_model();
  const std::vector<std::uint8_t> whole = encoded(good);
  ASSERT_TRUE(decode_model(with_graph_u32(whole, 16, 8), "same.sfnn"));  // the helper itself breaks nothing
  // Graph payload: tensor count, 11 x (c, h, w), layer count, then layer 0:
  // kind, input count, input, output, kernel h, kernel w, stride h, ...
  const std::size_t layer0 = 4 + 12 * good.tensors.size() + 4;
  const std::size_t graph_length = u32_at(whole, kHeaderBytes + 4);
  struct Case {
    const char* what;
    std::size_t at;
    std::uint32_t value;
  };
  const Case cases[] = {
      {"conv output channels disagree with its weights", 4 + 12 * 1, 9},
      {"pool output shape does not follow from its input", 4 + 12 * 2 + 4, 4},
      {"unknown layer kind", layer0, 99},
      {"a layer reads a tensor not yet written", layer0 + 8, 5},
      {"a stride of 0", layer0 + 24, 0},
      {"an output tensor that does not exist", graph_length - 4, 99},
  };
  for (const Case& c : cases) {
    Result<Model> r = decode_model(with_graph_u32(whole, c.at, c.value), "bad.sfnn");
    ASSERT_FALSE(r) << c.what;
    EXPECT_EQ(r.error().code, ErrorCode::kCorrupt) << c.what << ": " << r.error().message;
  }
  // The encoder refuses what the reader would refuse.
  Model bad = good;
  bad.layers[1].relu = true;  // a ReLU on a pool
  Result<std::vector<std::uint8_t>> refused = encode_model(bad);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, ErrorCode::kInvalidArgument);
  // The int8 section must match the graph.
  Model q = good;
  q.quant = test::some_quant(good);
  ASSERT_TRUE(validate_model(q));
  Model missing_tensor = q;
  missing_tensor.quant->tensors.pop_back();
  EXPECT_FALSE(validate_model(missing_tensor));
  Model missing_channel = q;
  missing_channel.quant->weight_scales[0].pop_back();
  EXPECT_FALSE(validate_model(missing_channel));
  Model bad_zero_point = q;
  bad_zero_point.quant->tensors[0].zero_point = 256;
  EXPECT_FALSE(validate_model(bad_zero_point));
}

TEST(ModelFile, MissingFileIsIoError) {
  Result<Model> r = read_model(scratch_dir() / "absent.sfnn");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kIo);
}

}  // namespace
}  // namespace sparseface::nn
