// Model files: what is written reads back equal; every cut is truncation,
// every flipped bit corruption (or, in the version field, an unknown
// version), in version 1 and in version 2 (7-bit activations); a
// well-framed file with an inconsistent graph is refused.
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
  const auto crc =
      static_cast<std::uint32_t>(crc32(crc32(0L, Z_NULL, 0), bytes.data() + kPayload, static_cast<uInt>(length)));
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
  EXPECT_EQ(read_bytes(path)[8], 1);  // every largest code 255: version 1
  m.quant = test::some_quant(m, 127);
  ASSERT_TRUE(write_model(path, m));
  EXPECT_EQ(read_bytes(path)[8], 2);
  back = read_model(path);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(*back, m);
  EXPECT_EQ(back->quant->tensors[0].max_code, 127);
  EXPECT_FALSE(std::filesystem::exists(scratch_dir() / "m.sfnn.partial"));
}

// A version-1 file is the version-2 layout without the largest codes: the
// same model with every code at 255 reads back from both.
TEST(ModelFile, VersionOneReadsAsLargestCode255) {
  Model m = every_layer_model();
  m.quant = test::some_quant(m);
  const std::vector<std::uint8_t> v1 = encoded(m);
  ASSERT_EQ(v1[8], 1);
  Result<Model> back = decode_model(v1, "v1.sfnn");
  ASSERT_TRUE(back) << back.error().message;
  for (const TensorQuant& t : back->quant->tensors) EXPECT_EQ(t.max_code, 255);
  // The version field of a v1 file set to 2 (its CRC made right) reads the section with
  // the wrong layout: refused as corrupt, not misread.
  std::vector<std::uint8_t> relabelled = v1;
  relabelled[8] = 2;
  const auto crc = static_cast<std::uint32_t>(crc32(crc32(0L, Z_NULL, 0), relabelled.data(), 16));
  for (int i = 0; i < 4; ++i) relabelled[16 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
  Result<Model> misread = decode_model(relabelled, "relabelled.sfnn");
  ASSERT_FALSE(misread);
  EXPECT_EQ(misread.error().code, ErrorCode::kCorrupt) << misread.error().message;
  // A newer version than this build reads.
  relabelled[8] = static_cast<std::uint8_t>(kModelFormatVersion + 1);
  Result<Model> newer = decode_model(relabelled, "newer.sfnn");
  ASSERT_FALSE(newer);
  EXPECT_EQ(newer.error().code, ErrorCode::kVersion);
}

TEST(ModelFile, SameModelSameBytes) {
  EXPECT_EQ(encoded(every_layer_model(3)), encoded(every_layer_model(3)));
  EXPECT_NE(encoded(every_layer_model(3)), encoded(every_layer_model(4)));
}

TEST(ModelFile, EveryCutIsTruncation) {
  for (const std::int32_t max_code : {255, 127}) {
    Model m = every_layer_model();
    m.quant = test::some_quant(m, max_code);
    const std::vector<std::uint8_t> whole = encoded(m);
    for (std::size_t cut = 0; cut < whole.size(); ++cut) {
      Result<Model> r = decode_model(std::span(whole).first(cut), "cut.sfnn");
      ASSERT_FALSE(r) << "cut at " << cut;
      ASSERT_EQ(r.error().code, ErrorCode::kTruncated) << "cut at " << cut << ": " << r.error().message;
      ASSERT_NE(r.error().message.find("cut.sfnn"), std::string::npos);
    }
  }
}

TEST(ModelFile, EveryFlippedBitIsCorruptOrWrongVersion) {
  for (const std::int32_t max_code : {255, 127}) {
    Model m = every_layer_model();
    m.quant = test::some_quant(m, max_code);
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
  // The largest code: in [1, 255], and at least the zero point.
  for (const std::int32_t max_code : {0, 256, -1}) {
    Model bad_code = q;
    bad_code.quant->tensors[1].max_code = max_code;
    EXPECT_FALSE(validate_model(bad_code)) << max_code;
  }
  Model zero_point_above_code = q;
  zero_point_above_code.quant->tensors[1].zero_point = 100;
  zero_point_above_code.quant->tensors[1].max_code = 99;
  EXPECT_FALSE(validate_model(zero_point_above_code));
  zero_point_above_code.quant->tensors[1].max_code = 100;
  EXPECT_TRUE(validate_model(zero_point_above_code));
}

TEST(ModelFile, MissingFileIsIoError) {
  Result<Model> r = read_model(scratch_dir() / "absent.sfnn");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kIo);
}

}  // namespace
}  // namespace sparseface::nn
