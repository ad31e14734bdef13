// Recordings (dataset files of kind 3, IR frames): frames come back bit for
// bit at 8 and 10 bits, the payload is laid out as FORMAT.md says, the writer
// refuses frames it could not give back exactly, and damage (cuts, flipped
// bits, forged payloads with valid checksums) is always reported.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cstring>
#include <memory>
#include <vector>

#include "io/dataset_file.h"
#include "io_test_support.h"

namespace sparseface {
namespace {

using test::make_ir_frame;
using test::read_bytes;
using test::scratch_dir;
using test::write_bytes;

constexpr std::size_t kHeaderBytes = 20;
constexpr std::size_t kTrailerBytes = 28;
constexpr std::size_t kFramingBytes = 8;    // length + crc(length) before each payload
constexpr std::size_t kIrHeaderBytes = 32;  // the IR frame payload's fixed fields

std::uint32_t get_u32(const std::vector<std::uint8_t>& bytes, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t{bytes[at + i]} << (8 * i);
  return v;
}

std::uint64_t get_u64(const std::vector<std::uint8_t>& bytes, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= std::uint64_t{bytes[at + i]} << (8 * i);
  return v;
}

void put_u32(std::vector<std::uint8_t>& bytes, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) bytes[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

std::uint32_t crc_of(const std::vector<std::uint8_t>& bytes, std::size_t at, std::size_t n) {
  return static_cast<std::uint32_t>(crc32(crc32(0L, Z_NULL, 0), bytes.data() + at, static_cast<uInt>(n)));
}

// Every byte of the struct, header and the whole pixel capacity.
void expect_same_bytes(const IrFrame& expected, const IrFrame& actual) {
  EXPECT_EQ(expected.version, actual.version);
  EXPECT_EQ(expected.width, actual.width);
  EXPECT_EQ(expected.height, actual.height);
  EXPECT_EQ(expected.bits_per_pixel, actual.bits_per_pixel);
  EXPECT_EQ(expected.sequence_number, actual.sequence_number);
  EXPECT_EQ(expected.capture_time_ns, actual.capture_time_ns);
  EXPECT_EQ(expected.sensor_id, actual.sensor_id);
  EXPECT_EQ(expected.valid, actual.valid);
  EXPECT_EQ(std::memcmp(&expected, &actual, sizeof(IrFrame)), 0) << "frames differ somewhere in their bytes";
}

Status read_all_status(const std::filesystem::path& path) {
  Result<std::vector<std::unique_ptr<IrFrame>>> read = read_all_ir_frames(path);
  if (!read) return read.error();
  return ok_status();
}

TEST(IrFrameFile, RandomFramesAt8And10BitsComeBackBitForBit) {
  const auto path = scratch_dir() / "recording.spf";
  std::vector<std::unique_ptr<IrFrame>> frames;
  frames.push_back(make_ir_frame(1, 640, 480, 10));
  frames.push_back(make_ir_frame(2, 640, 480, 8));
  frames.push_back(make_ir_frame(3, kIrFrameMaxWidth, kIrFrameMaxHeight, 10));
  frames.push_back(make_ir_frame(4, 1, 1, 8));
  frames.push_back(make_ir_frame(5, 17, 5, 10));
  frames.push_back(make_ir_frame(6, kIrFrameMaxWidth, kIrFrameMaxHeight, 8));
  // The extremes of each depth.
  frames[4]->pixels[0] = 1023;
  frames[4]->pixels[1] = 0;
  frames[1]->pixels[0] = 255;
  const Status written = write_ir_frames(path, frames);
  ASSERT_TRUE(written) << written.error().message;

  Result<std::vector<std::unique_ptr<IrFrame>>> read = read_all_ir_frames(path);
  ASSERT_TRUE(read) << read.error().message;
  ASSERT_EQ(read->size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    SCOPED_TRACE("frame " + std::to_string(i));
    expect_same_bytes(*frames[i], *(*read)[i]);
  }
}

TEST(IrFrameFile, AReusedFrameIsOverwrittenCompletely) {
  // Streaming into one frame: a small frame after a full one leaves nothing
  // of the full one behind.
  const auto path = scratch_dir() / "recording.spf";
  std::vector<std::unique_ptr<IrFrame>> frames;
  frames.push_back(make_ir_frame(10, kIrFrameMaxWidth, kIrFrameMaxHeight, 10));
  frames.push_back(make_ir_frame(11, 33, 7, 8));
  ASSERT_TRUE(write_ir_frames(path, frames));

  Result<DatasetReader> opened = DatasetReader::open(path);
  ASSERT_TRUE(opened) << opened.error().message;
  DatasetReader reader = std::move(opened).value();
  EXPECT_EQ(reader.kind(), DatasetKind::kIrFrames);
  auto frame = std::make_unique<IrFrame>();
  frame->valid = 7;
  frame->version = 99;
  for (const auto& expected : frames) {
    Result<bool> more = reader.next(*frame);
    ASSERT_TRUE(more) << more.error().message;
    ASSERT_TRUE(*more);
    expect_same_bytes(*expected, *frame);
  }
  Result<bool> end = reader.next(*frame);
  ASSERT_TRUE(end) << end.error().message;
  EXPECT_FALSE(*end);
  EXPECT_EQ(reader.records_read(), 2u);
}

TEST(IrFrameFile, PayloadIsLaidOutAsDocumented) {
  const auto path = scratch_dir() / "recording.spf";
  std::vector<std::unique_ptr<IrFrame>> frames;
  frames.push_back(make_ir_frame(20, 3, 2, 10));
  frames.push_back(make_ir_frame(21, 5, 1, 8));
  frames[0]->pixels[0] = 0x3A5;  // 10-bit: u16 little-endian, a5 03
  ASSERT_TRUE(write_ir_frames(path, frames));
  const std::vector<std::uint8_t> bytes = read_bytes(path);

  // Header: magic, version 1, kind 3.
  EXPECT_EQ(std::memcmp(bytes.data(), "SPFDATA", 8), 0);
  EXPECT_EQ(get_u32(bytes, 8), 1u);
  EXPECT_EQ(get_u32(bytes, 12), 3u);

  const std::size_t first = kHeaderBytes;
  ASSERT_EQ(get_u32(bytes, first), kIrHeaderBytes + 3 * 2 * 2);
  const std::size_t p = first + kFramingBytes;
  EXPECT_EQ(get_u64(bytes, p), frames[0]->sequence_number);
  EXPECT_EQ(static_cast<std::int64_t>(get_u64(bytes, p + 8)), frames[0]->capture_time_ns);
  EXPECT_EQ(get_u32(bytes, p + 16), frames[0]->sensor_id);
  EXPECT_EQ(get_u32(bytes, p + 20), 3u);
  EXPECT_EQ(get_u32(bytes, p + 24), 2u);
  EXPECT_EQ(get_u32(bytes, p + 28), 10u);
  EXPECT_EQ(bytes[p + 32], 0xA5);
  EXPECT_EQ(bytes[p + 33], 0x03);
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(bytes[p + 32 + 2 * i] | (bytes[p + 33 + 2 * i] << 8), frames[0]->pixels[i]) << "pixel " << i;
  }

  const std::size_t second = p + get_u32(bytes, first) + 4;
  ASSERT_EQ(get_u32(bytes, second), kIrHeaderBytes + 5);  // 8-bit: one byte a pixel
  const std::size_t q = second + kFramingBytes;
  EXPECT_EQ(get_u32(bytes, q + 28), 8u);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(bytes[q + 32 + i], frames[1]->pixels[i]) << "pixel " << i;
  EXPECT_EQ(second + kFramingBytes + kIrHeaderBytes + 5 + 4 + kTrailerBytes, bytes.size());
}

TEST(IrFrameFile, SameFramesGiveTheSameBytes) {
  const auto dir = scratch_dir();
  std::vector<std::unique_ptr<IrFrame>> frames;
  frames.push_back(make_ir_frame(30, 64, 48, 10));
  frames.push_back(make_ir_frame(31, 64, 48, 8));
  ASSERT_TRUE(write_ir_frames(dir / "a.spf", frames));
  // Garbage in the unused capacity is not written.
  for (std::size_t i = 64 * 48; i < 64 * 48 + 100; ++i) frames[0]->pixels[i] = 0xFFFF;
  ASSERT_TRUE(write_ir_frames(dir / "b.spf", frames));
  EXPECT_EQ(read_bytes(dir / "a.spf"), read_bytes(dir / "b.spf"));
}

TEST(IrFrameFile, WriterRefusesFramesItCannotGiveBackAndStaysUsable) {
  const auto path = scratch_dir() / "recording.spf";
  Result<DatasetWriter> created = DatasetWriter::create(path, DatasetKind::kIrFrames);
  ASSERT_TRUE(created) << created.error().message;
  DatasetWriter writer = std::move(created).value();

  struct Case {
    const char* what;
    void (*spoil)(IrFrame&);
    const char* message;
  };
  const Case cases[] = {
      {"10-bit pixel at 1024", [](IrFrame& f) { f.pixels[f.width + 2] = 1024; }, "pixel (2, 1) is 1024"},
      {"8-bit pixel at 256",
       [](IrFrame& f) {
         f.bits_per_pixel = 8;
         f.pixels[3] = 256;
       },
       "over the 8-bit depth"},
      {"width 0", [](IrFrame& f) { f.width = 0; }, "out of range"},
      {"height over capacity", [](IrFrame& f) { f.height = kIrFrameMaxHeight + 1; }, "out of range"},
      {"12 bits", [](IrFrame& f) { f.bits_per_pixel = 12; }, "8 or 10"},
      {"not valid", [](IrFrame& f) { f.valid = 0; }, "not marked valid"},
      {"other version", [](IrFrame& f) { f.version = kIrFrameVersion + 1; }, "version"},
  };
  for (const Case& c : cases) {
    auto frame = make_ir_frame(40, 8, 4, 10);
    for (std::size_t i = 0; i < 32; ++i) frame->pixels[i] &= 0xFF;  // also valid at 8 bits
    c.spoil(*frame);
    const Status s = writer.append(*frame);
    ASSERT_FALSE(s) << c.what;
    EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument) << c.what;
    EXPECT_NE(s.error().message.find(c.message), std::string::npos) << c.what << ": " << s.error().message;
    EXPECT_NE(s.error().message.find("recording.spf"), std::string::npos) << s.error().message;
  }
  const auto good = make_ir_frame(41, 8, 4, 10);
  ASSERT_TRUE(writer.append(*good));
  ASSERT_TRUE(writer.close());

  Result<std::vector<std::unique_ptr<IrFrame>>> read = read_all_ir_frames(path);
  ASSERT_TRUE(read) << read.error().message;
  ASSERT_EQ(read->size(), 1u);
  expect_same_bytes(*good, *(*read)[0]);
}

TEST(IrFrameFile, KindsDoNotMix) {
  const auto dir = scratch_dir();
  Result<DatasetWriter> created = DatasetWriter::create(dir / "sequences.spf", DatasetKind::kSequences);
  ASSERT_TRUE(created);
  const auto frame = make_ir_frame(50, 4, 4, 8);
  const Status s = created->append(*frame);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);

  std::vector<std::unique_ptr<IrFrame>> frames;
  frames.push_back(make_ir_frame(51, 4, 4, 8));
  ASSERT_TRUE(write_ir_frames(dir / "recording.spf", frames));
  Result<DatasetReader> opened = DatasetReader::open(dir / "recording.spf");
  ASSERT_TRUE(opened);
  SequenceRecord record;
  const Result<bool> wrong = opened->next(record);
  ASSERT_FALSE(wrong);
  EXPECT_EQ(wrong.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(wrong.error().message.find("IR frames"), std::string::npos) << wrong.error().message;
  auto out = std::make_unique<IrFrame>();
  const Result<bool> right = opened->next(*out);  // the reader is still where it was
  ASSERT_TRUE(right) << right.error().message;
  EXPECT_TRUE(*right);

  const Result<std::vector<SequenceRecord>> as_sequences = read_all_sequences(dir / "recording.spf");
  ASSERT_FALSE(as_sequences);
  EXPECT_EQ(as_sequences.error().code, ErrorCode::kInvalidArgument);
}

class IrFrameDamage : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = scratch_dir();
    path_ = dir_ / "recording.spf";
    damaged_ = dir_ / "damaged.spf";
    std::vector<std::unique_ptr<IrFrame>> frames;
    frames.push_back(make_ir_frame(60, 9, 4, 10));
    frames.push_back(make_ir_frame(61, 7, 3, 8));
    ASSERT_TRUE(write_ir_frames(path_, frames));
    whole_ = read_bytes(path_);
    frame_ = std::make_unique<IrFrame>();
  }

  Status read_damaged(const std::vector<std::uint8_t>& bytes) {
    write_bytes(damaged_, bytes);
    return read_into_one_frame(damaged_);
  }

  // The whole file through one frame: a fresh 2 MB allocation per read makes
  // thousands of reads slow under AddressSanitizer.
  Status read_into_one_frame(const std::filesystem::path& path) {
    Result<DatasetReader> opened = DatasetReader::open(path);
    if (!opened) return opened.error();
    for (;;) {
      Result<bool> more = opened->next(*frame_);
      if (!more) return more.error();
      if (!*more) return ok_status();
    }
  }

  // Overwrites a u32 of the first record's payload and fixes the payload's
  // checksum, as a buggy or hostile writer would.
  Status forge(std::size_t payload_offset, std::uint32_t value, std::size_t width = 4) {
    std::vector<std::uint8_t> bytes = whole_;
    const std::size_t payload = kHeaderBytes + kFramingBytes;
    const std::uint32_t length = get_u32(bytes, kHeaderBytes);
    for (std::size_t i = 0; i < width; ++i) {
      bytes[payload + payload_offset + i] = static_cast<std::uint8_t>(value >> (8 * i));
    }
    put_u32(bytes, payload + length, crc_of(bytes, payload, length));
    return read_damaged(bytes);
  }

  std::filesystem::path dir_, path_, damaged_;
  std::vector<std::uint8_t> whole_;
  std::unique_ptr<IrFrame> frame_;
};

TEST_F(IrFrameDamage, IntactFileReads) {
  EXPECT_TRUE(read_all_status(path_));
  EXPECT_TRUE(read_into_one_frame(path_));
}

TEST_F(IrFrameDamage, EveryCutIsTruncation) {
  for (std::size_t cut = 0; cut < whole_.size(); ++cut) {
    const Status s = read_damaged({whole_.begin(), whole_.begin() + static_cast<std::ptrdiff_t>(cut)});
    ASSERT_FALSE(s) << "cut at " << cut;
    ASSERT_EQ(s.error().code, ErrorCode::kTruncated) << "cut at " << cut << ": " << s.error().message;
    ASSERT_NE(s.error().message.find("damaged.spf"), std::string::npos) << s.error().message;
  }
}

TEST_F(IrFrameDamage, EveryFlippedBitAfterTheHeaderIsCorrupt) {
  for (std::size_t at = kHeaderBytes; at < whole_.size(); ++at) {
    for (int bit = 0; bit < 8; ++bit) {
      std::vector<std::uint8_t> bytes = whole_;
      bytes[at] ^= static_cast<std::uint8_t>(1u << bit);
      const Status s = read_damaged(bytes);
      ASSERT_FALSE(s) << "byte " << at << " bit " << bit;
      ASSERT_EQ(s.error().code, ErrorCode::kCorrupt) << "byte " << at << " bit " << bit << ": " << s.error().message;
      ASSERT_NE(s.error().message.find("damaged.spf"), std::string::npos) << s.error().message;
    }
  }
}

TEST_F(IrFrameDamage, FlippedHeaderBitsAreRejected) {
  test::expect_flipped_header_bits_rejected(
      whole_, [this](const std::vector<std::uint8_t>& bytes) { return read_damaged(bytes); });
}

// Payload offsets (FORMAT.md): width at 20, height at 24, bits at 28, the
// first pixel at 32. The first frame is 9 x 4 at 10 bits.
TEST_F(IrFrameDamage, PixelOverTheBitDepthIsCorrupt) {
  const Status s = forge(32 + 2 * 10, 1024, 2);  // pixel (1, 1)
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(s.error().message.find("pixel (1, 1) is 1024, over the 10-bit depth"), std::string::npos)
      << s.error().message;
  EXPECT_NE(s.error().message.find("record 0 at byte 20"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("damaged.spf"), std::string::npos) << s.error().message;

  const Status top = forge(32, 0xFFFF, 2);
  ASSERT_FALSE(top);
  EXPECT_EQ(top.error().code, ErrorCode::kCorrupt);
}

TEST_F(IrFrameDamage, ImpossibleHeadersAreCorrupt) {
  struct Case {
    std::size_t offset;
    std::uint32_t value;
    const char* message;
  };
  const Case cases[] = {
      {20, kIrFrameMaxWidth + 1, "capacity"},
      {24, kIrFrameMaxHeight + 1, "capacity"},
      {20, 0, "out of range"},
      {24, 0, "out of range"},
      {28, 12, "8 or 10"},
      {28, 16, "8 or 10"},
      {24, 3, "needs 54 pixel bytes, payload has 72"},  // a size that does not match the pixels
      {28, 8, "needs 36 pixel bytes, payload has 72"},
  };
  for (const Case& c : cases) {
    const Status s = forge(c.offset, c.value);
    ASSERT_FALSE(s) << c.offset << " = " << c.value;
    EXPECT_EQ(s.error().code, ErrorCode::kCorrupt) << c.offset << " = " << c.value;
    EXPECT_NE(s.error().message.find(c.message), std::string::npos) << s.error().message;
  }
}

}  // namespace
}  // namespace sparseface
