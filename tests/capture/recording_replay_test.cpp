// ReplaySource over recordings written with DatasetWriter: the frames come
// back bit for bit, loop mode wraps, damage is an error naming the file, and
// the io codec's rules for IR frames agree with check() in capture/.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "common/scratch_dir.h"
#include "frames/ir_frame.h"
#include "capture/ir_recording.h"
#include "io/dataset_file.h"

namespace sparseface {
namespace {

std::filesystem::path scratch_dir() { return testing::scratch_dir("capture"); }

// Value-initialised on the heap (the struct is about 2 MB), so the unused
// capacity is zero as the reader leaves it; random pixels below 2^bits.
std::unique_ptr<IrFrame> make_frame(std::uint32_t seed, std::uint32_t width, std::uint32_t height, std::uint32_t bits) {
  auto frame = std::make_unique<IrFrame>();
  frame->width = width;
  frame->height = height;
  frame->bits_per_pixel = bits;
  frame->sequence_number = 100 + seed;
  frame->capture_time_ns = 1'000'000'000LL + static_cast<std::int64_t>(seed) * 16'666'667LL;
  frame->sensor_id = 3;
  frame->valid = 1;
  std::mt19937 rng(seed);
  for (std::size_t i = 0; i < std::size_t{width} * height; ++i) {
    frame->pixels[i] = static_cast<std::uint16_t>(rng() & ((1u << bits) - 1));
  }
  return frame;
}

bool same_bytes(const IrFrame& a, const IrFrame& b) { return std::memcmp(&a, &b, sizeof(IrFrame)) == 0; }

class RecordingReplay : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = scratch_dir();
    path_ = dir_ / "recording.spf";
    for (std::uint32_t i = 0; i < 5; ++i) frames_.push_back(make_frame(i, 640, 480, i % 2 == 0 ? 10 : 8));
    Result<DatasetWriter> created = DatasetWriter::create(path_, DatasetKind::kIrFrames);
    ASSERT_TRUE(created) << created.error().message;
    DatasetWriter writer = std::move(created).value();
    for (const auto& frame : frames_) {
      const Status s = writer.append(*frame);
      ASSERT_TRUE(s) << s.error().message;
    }
    const Status closed = writer.close();
    ASSERT_TRUE(closed) << closed.error().message;
    frame_ = std::make_unique<IrFrame>();
  }

  std::unique_ptr<ReplaySource> open(const std::filesystem::path& path, bool loop) {
    Result<std::unique_ptr<ReplaySource>> opened = ReplaySource::open(path, loop);
    EXPECT_TRUE(opened) << opened.error().message;
    return opened ? std::move(opened).value() : nullptr;
  }

  std::filesystem::path dir_, path_;
  std::vector<std::unique_ptr<IrFrame>> frames_;
  std::unique_ptr<IrFrame> frame_;  // what the source fills
};

TEST_F(RecordingReplay, GivesTheFramesBackBitForBit) {
  std::unique_ptr<ReplaySource> source = open(path_, false);
  ASSERT_TRUE(source);
  EXPECT_NE(std::string(source->name()).find("recording.spf"), std::string::npos) << source->name();
  EXPECT_FALSE(source->loop());
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    Result<bool> more = source->next(*frame_);
    ASSERT_TRUE(more) << more.error().message;
    ASSERT_TRUE(*more) << "frame " << i;
    EXPECT_TRUE(same_bytes(*frames_[i], *frame_)) << "frame " << i;
    EXPECT_EQ(check(*frame_, true), IrFrameCheck::kOk);
  }
  for (int again = 0; again < 2; ++again) {
    Result<bool> more = source->next(*frame_);
    ASSERT_TRUE(more) << more.error().message;
    EXPECT_FALSE(*more);
  }
  EXPECT_EQ(source->frames_delivered(), 5u);
  EXPECT_EQ(source->passes(), 1u);
}

TEST_F(RecordingReplay, ThroughTheInterface) {
  std::unique_ptr<ReplaySource> replay = open(path_, false);
  ASSERT_TRUE(replay);
  std::unique_ptr<FrameSource> source = std::move(replay);
  std::size_t n = 0;
  for (;;) {
    Result<bool> more = source->next(*frame_);
    ASSERT_TRUE(more) << more.error().message;
    if (!*more) break;
    ASSERT_LT(n, frames_.size());
    EXPECT_TRUE(same_bytes(*frames_[n], *frame_)) << "frame " << n;
    ++n;
  }
  EXPECT_EQ(n, frames_.size());
}

TEST_F(RecordingReplay, LoopModeWraps) {
  std::unique_ptr<ReplaySource> source = open(path_, true);
  ASSERT_TRUE(source);
  EXPECT_TRUE(source->loop());
  for (std::size_t i = 0; i < 3 * frames_.size() + 2; ++i) {
    Result<bool> more = source->next(*frame_);
    ASSERT_TRUE(more) << more.error().message;
    ASSERT_TRUE(*more) << "frame " << i;
    EXPECT_TRUE(same_bytes(*frames_[i % frames_.size()], *frame_)) << "frame " << i;
  }
  EXPECT_EQ(source->passes(), 3u);
  EXPECT_EQ(source->frames_delivered(), 3 * frames_.size() + 2);
}

TEST_F(RecordingReplay, AnEmptyRecordingEndsEvenInLoopMode) {
  const auto empty = dir_ / "empty.spf";
  Result<DatasetWriter> created = DatasetWriter::create(empty, DatasetKind::kIrFrames);
  ASSERT_TRUE(created);
  ASSERT_TRUE(created->close());
  std::unique_ptr<ReplaySource> source = open(empty, true);
  ASSERT_TRUE(source);
  for (int again = 0; again < 2; ++again) {
    Result<bool> more = source->next(*frame_);
    ASSERT_TRUE(more) << more.error().message;
    EXPECT_FALSE(*more);
  }
}

TEST_F(RecordingReplay, ACorruptedFrameIsAnErrorNamingTheFile) {
  // Flip one pixel bit of the third frame: its payload checksum fails.
  std::vector<char> bytes;
  {
    std::ifstream in(path_, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::size_t record = 8 + 32 + 4;  // framing, IR header, payload crc; pixels in between
  const std::size_t ten_bit = record + 640 * 480 * 2, eight_bit = record + 640 * 480;
  const std::size_t third = 20 + ten_bit + eight_bit;
  ASSERT_LT(third + 8 + 32 + 1000, bytes.size());
  bytes[third + 8 + 32 + 1000] ^= 0x01;
  const auto damaged = dir_ / "damaged-take.spf";
  {
    std::ofstream out(damaged, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }

  for (const bool loop : {false, true}) {
    std::unique_ptr<ReplaySource> source = open(damaged, loop);
    ASSERT_TRUE(source);
    for (std::size_t i = 0; i < 2; ++i) {
      Result<bool> more = source->next(*frame_);
      ASSERT_TRUE(more) << more.error().message;
      ASSERT_TRUE(*more);
      EXPECT_TRUE(same_bytes(*frames_[i], *frame_));
    }
    for (int again = 0; again < 2; ++again) {  // and it stays failed
      Result<bool> more = source->next(*frame_);
      ASSERT_FALSE(more);
      EXPECT_EQ(more.error().code, ErrorCode::kCorrupt);
      EXPECT_NE(more.error().message.find("damaged-take.spf"), std::string::npos) << more.error().message;
      EXPECT_NE(more.error().message.find("record 2"), std::string::npos) << more.error().message;
    }
  }
}

TEST_F(RecordingReplay, ATruncatedRecordingIsAnErrorEvenInLoopMode) {
  const auto cut = dir_ / "cut.spf";
  std::filesystem::copy_file(path_, cut);
  std::filesystem::resize_file(cut, std::filesystem::file_size(path_) - 28);  // no trailer
  std::unique_ptr<ReplaySource> source = open(cut, true);
  ASSERT_TRUE(source);
  for (std::size_t i = 0; i < frames_.size(); ++i) ASSERT_TRUE(source->next(*frame_));
  Result<bool> more = source->next(*frame_);
  ASSERT_FALSE(more);
  EXPECT_EQ(more.error().code, ErrorCode::kTruncated);
  EXPECT_NE(more.error().message.find("cut.spf"), std::string::npos) << more.error().message;
}

TEST_F(RecordingReplay, OpenRefusesWhatIsNotARecording) {
  const Result<std::unique_ptr<ReplaySource>> missing = ReplaySource::open(dir_ / "missing.spf");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kIo);
  EXPECT_NE(missing.error().message.find("missing.spf"), std::string::npos) << missing.error().message;

  const auto sequences = dir_ / "sequences.spf";
  ASSERT_TRUE(write_sequences(sequences, {}));
  const Result<std::unique_ptr<ReplaySource>> other = ReplaySource::open(sequences);
  ASSERT_FALSE(other);
  EXPECT_EQ(other.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(other.error().message.find("sequences.spf"), std::string::npos) << other.error().message;
}

// io reimplements capture's check() for IR frames (io cannot link capture):
// what check(frame, true) refuses, the writer refuses too, and the other way
// round.
TEST(RecordingCodec, WriterAgreesWithCheck) {
  const auto path = scratch_dir() / "recording.spf";
  Result<DatasetWriter> created = DatasetWriter::create(path, DatasetKind::kIrFrames);
  ASSERT_TRUE(created);
  DatasetWriter writer = std::move(created).value();
  using Spoil = void (*)(IrFrame&);
  const Spoil spoils[] = {
      [](IrFrame&) {},
      [](IrFrame& f) { f.version = 0; },
      [](IrFrame& f) { f.width = 0; },
      [](IrFrame& f) { f.height = 0; },
      [](IrFrame& f) { f.width = kIrFrameMaxWidth + 1; },
      [](IrFrame& f) { f.height = kIrFrameMaxHeight + 1; },
      [](IrFrame& f) {
        f.width = kIrFrameMaxWidth;
        f.height = kIrFrameMaxHeight;
      },
      [](IrFrame& f) { f.bits_per_pixel = 9; },
      [](IrFrame& f) { f.bits_per_pixel = 16; },
      [](IrFrame& f) { f.bits_per_pixel = 8; },  // pixels up to 1023 now overflow
      [](IrFrame& f) { f.valid = 0; },
      [](IrFrame& f) { f.valid = 2; },
      [](IrFrame& f) { f.pixels[7] = 1024; },
      [](IrFrame& f) { f.pixels[7] = 1023; },
  };
  for (std::size_t i = 0; i < std::size(spoils); ++i) {
    auto frame = make_frame(static_cast<std::uint32_t>(i), 16, 8, 10);
    frame->pixels[0] = 1023;
    spoils[i](*frame);
    const bool ok = check(*frame, true) == IrFrameCheck::kOk;
    const Status s = writer.append(*frame);
    EXPECT_EQ(static_cast<bool>(s), ok) << "case " << i << ": check says " << to_string(check(*frame, true))
                                        << (s ? "" : ", writer says " + s.error().message);
  }
  ASSERT_TRUE(writer.close());
}

}  // namespace
}  // namespace sparseface
