// Damaged dataset files: every cut is reported as truncation, every flipped
// bit as corruption (or, in the version field, as an unknown version), never
// a crash and never a wrong record passed off as good.
#include <gtest/gtest.h>
#include <zlib.h>

#include <bit>
#include <cstring>
#include <limits>

#include "io/dataset_file.h"
#include "io_test_support.h"

namespace sparseface {
namespace {

using test::read_bytes;
using test::scratch_dir;
using test::write_bytes;

constexpr std::size_t kHeaderBytes = 20;
constexpr std::size_t kTrailerBytes = 28;
constexpr std::size_t kFramingBytes = 8;  // length + crc(length) before each payload

// Reads a whole file of either kind, reporting only the outcome.
Status read_any(const std::filesystem::path& path) {
  Result<DatasetReader> opened = DatasetReader::open(path);
  if (!opened) return opened.error();
  DatasetReader reader = std::move(opened).value();
  for (;;) {
    Result<bool> more = false;
    if (reader.kind() == DatasetKind::kSequences) {
      SequenceRecord record;
      more = reader.next(record);
    } else {
      PairRecord record;
      more = reader.next(record);
    }
    if (!more) return more.error();
    if (!*more) return ok_status();
  }
}

std::uint32_t get_u32(const std::vector<std::uint8_t>& bytes, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t{bytes[at + i]} << (8 * i);
  return v;
}

void put_u32(std::vector<std::uint8_t>& bytes, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) bytes[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

std::uint32_t crc_of(const std::vector<std::uint8_t>& bytes, std::size_t at, std::size_t n) {
  return static_cast<std::uint32_t>(crc32(crc32(0L, Z_NULL, 0), bytes.data() + at, static_cast<uInt>(n)));
}

// Where each record starts (its length field), from the framing itself.
std::vector<std::size_t> record_starts(const std::vector<std::uint8_t>& bytes) {
  std::vector<std::size_t> starts;
  std::size_t at = kHeaderBytes;
  while (at + kTrailerBytes < bytes.size()) {
    starts.push_back(at);
    at += kFramingBytes + get_u32(bytes, at) + 4;
  }
  EXPECT_EQ(at + kTrailerBytes, bytes.size());
  return starts;
}

class DatasetDamage : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = scratch_dir();
    sequences_ = dir_ / "sequences.spf";
    pairs_ = dir_ / "pairs.spf";
    ASSERT_TRUE(write_sequences(sequences_, std::vector{test::make_sequence(1, 2, 6), test::make_sequence(2, 1, 3)}));
    ASSERT_TRUE(write_pairs(pairs_, std::vector{test::make_pair(1, 5), test::make_pair(2, 2)}));
    damaged_ = dir_ / "damaged.spf";
  }

  Status read_damaged(const std::vector<std::uint8_t>& bytes) {
    write_bytes(damaged_, bytes);
    return read_any(damaged_);
  }

  std::filesystem::path dir_, sequences_, pairs_, damaged_;
};

TEST_F(DatasetDamage, IntactFilesRead) {
  EXPECT_TRUE(read_any(sequences_));
  EXPECT_TRUE(read_any(pairs_));
}

TEST_F(DatasetDamage, EveryCutIsTruncation) {
  for (const auto& path : {sequences_, pairs_}) {
    const std::vector<std::uint8_t> whole = read_bytes(path);
    for (std::size_t cut = 0; cut < whole.size(); ++cut) {
      const Status s = read_damaged({whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(cut)});
      ASSERT_FALSE(s) << path << " cut at " << cut;
      ASSERT_EQ(s.error().code, ErrorCode::kTruncated) << "cut at " << cut << ": " << s.error().message;
      ASSERT_NE(s.error().message.find("damaged.spf"), std::string::npos) << s.error().message;
    }
  }
}

TEST_F(DatasetDamage, CutAtTheLastRecordBoundaryNamesTheMissingTrailer) {
  const std::vector<std::uint8_t> whole = read_bytes(sequences_);
  const std::size_t boundary = whole.size() - kTrailerBytes;
  const Status s = read_damaged({whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(boundary)});
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kTruncated);
  EXPECT_NE(s.error().message.find("record 2 at byte " + std::to_string(boundary)), std::string::npos)
      << s.error().message;
  EXPECT_NE(s.error().message.find("no trailer"), std::string::npos) << s.error().message;
}

TEST_F(DatasetDamage, AnyFlippedBitAfterTheHeaderIsCorrupt) {
  for (const auto& path : {sequences_, pairs_}) {
    const std::vector<std::uint8_t> whole = read_bytes(path);
    const std::vector<std::size_t> starts = record_starts(whole);
    ASSERT_EQ(starts.size(), 2u);
    for (std::size_t at = kHeaderBytes; at < whole.size(); ++at) {
      // Every bit of the framing (lengths, their checksums, the trailer), one
      // bit per byte elsewhere, rotating through the bit positions.
      bool framing = at >= whole.size() - kTrailerBytes;
      for (std::size_t start : starts) framing = framing || (at >= start && at < start + kFramingBytes);
      for (int bit = 0; bit < 8; ++bit) {
        if (!framing && bit != static_cast<int>(at % 8)) continue;
        std::vector<std::uint8_t> bytes = whole;
        bytes[at] ^= static_cast<std::uint8_t>(1u << bit);
        const Status s = read_damaged(bytes);
        ASSERT_FALSE(s) << path << " byte " << at << " bit " << bit;
        ASSERT_EQ(s.error().code, ErrorCode::kCorrupt) << "byte " << at << " bit " << bit << ": " << s.error().message;
      }
    }
  }
}

TEST_F(DatasetDamage, FlippedHeaderBitsAreRejected) {
  const std::vector<std::uint8_t> whole = read_bytes(pairs_);
  test::expect_flipped_header_bits_rejected(
      whole, [this](const std::vector<std::uint8_t>& bytes) { return read_damaged(bytes); });
}

TEST_F(DatasetDamage, WrongMagicIsCorrupt) {
  std::vector<std::uint8_t> bytes = read_bytes(sequences_);
  std::memcpy(bytes.data(), "PLY\nfoo\0", 8);
  const Status s = read_damaged(bytes);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(s.error().message.find("not a sparseface dataset file"), std::string::npos) << s.error().message;

  const Status tiny = read_damaged({'x', 'y'});
  ASSERT_FALSE(tiny);
  EXPECT_EQ(tiny.error().code, ErrorCode::kCorrupt);
}

TEST_F(DatasetDamage, NewerVersionIsRejectedEvenWithAValidChecksum) {
  std::vector<std::uint8_t> bytes = read_bytes(sequences_);
  put_u32(bytes, 8, 2);
  put_u32(bytes, 16, crc_of(bytes, 0, 16));
  const Status s = read_damaged(bytes);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kVersion);
  EXPECT_NE(s.error().message.find("format version 2"), std::string::npos) << s.error().message;
}

TEST_F(DatasetDamage, UnknownKindIsCorrupt) {
  std::vector<std::uint8_t> bytes = read_bytes(sequences_);
  put_u32(bytes, 12, 4);  // 1 to 3 are sequences, pairs, IR frames
  put_u32(bytes, 16, crc_of(bytes, 0, 16));
  const Status s = read_damaged(bytes);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(s.error().message.find("kind 4"), std::string::npos) << s.error().message;
}

TEST_F(DatasetDamage, BytesAfterTheTrailerAreCorrupt) {
  std::vector<std::uint8_t> bytes = read_bytes(pairs_);
  bytes.push_back(0);
  const Status s = read_damaged(bytes);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kCorrupt);
}

TEST_F(DatasetDamage, ADroppedRecordIsCaughtByTheTrailerCount) {
  const std::vector<std::uint8_t> whole = read_bytes(sequences_);
  const std::vector<std::size_t> starts = record_starts(whole);
  std::vector<std::uint8_t> bytes(whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(starts[1]));
  bytes.insert(bytes.end(), whole.end() - static_cast<std::ptrdiff_t>(kTrailerBytes), whole.end());
  const Status s = read_damaged(bytes);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(s.error().message.find("trailer says 2 records, the file has 1"), std::string::npos) << s.error().message;
}

// A payload with a valid checksum but impossible contents, as a buggy or
// hostile writer would make: still refused.
class ForgedPayload : public DatasetDamage {
 protected:
  // Sequence payload layout (FORMAT.md): seed u64, scan u32, frame count
  // u32, then pose 0 (48 bytes) and frame 0, whose point count is at 88 and
  // first x at 92.
  static constexpr std::size_t kPointCount = 88;
  static constexpr std::size_t kFirstX = 92;

  Status forge(std::size_t payload_offset, std::uint32_t value) {
    std::vector<std::uint8_t> bytes = read_bytes(sequences_);
    const std::size_t payload = kHeaderBytes + kFramingBytes;
    const std::uint32_t length = get_u32(bytes, kHeaderBytes);
    put_u32(bytes, payload + payload_offset, value);
    put_u32(bytes, payload + length, crc_of(bytes, payload, length));
    return read_damaged(bytes);
  }
};

TEST_F(ForgedPayload, PointCountAboveCapacity) {
  const Status s = forge(kPointCount, static_cast<std::uint32_t>(kSparseFrameCapacity) + 1);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(s.error().message.find("capacity"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("record 0 at byte 20"), std::string::npos) << s.error().message;
}

TEST_F(ForgedPayload, PointCountBeyondThePayload) {
  const Status s = forge(kPointCount, 4000);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kCorrupt);
}

TEST_F(ForgedPayload, NonFiniteCoordinate) {
  const Status s = forge(kFirstX, std::bit_cast<std::uint32_t>(std::numeric_limits<float>::quiet_NaN()));
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(s.error().message.find("non-finite"), std::string::npos) << s.error().message;
}

TEST_F(ForgedPayload, HugeLengthWithValidLengthChecksum) {
  std::vector<std::uint8_t> bytes = read_bytes(sequences_);
  put_u32(bytes, kHeaderBytes, 0x7FFFFFFFu);
  put_u32(bytes, kHeaderBytes + 4, crc_of(bytes, kHeaderBytes, 4));
  const Status s = read_damaged(bytes);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kCorrupt);
}

}  // namespace
}  // namespace sparseface
