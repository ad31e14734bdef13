// Dataset files written and read back: every field survives, the same
// records give the same bytes, and the writer's contract (.partial until
// close, bad records refused) holds.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "io/dataset_file.h"
#include "io_test_support.h"

namespace sparseface {
namespace {

using test::make_pair;
using test::make_sequence;
using test::scratch_dir;

TEST(DatasetRoundTrip, SequencesKeepEveryField) {
  const auto path = scratch_dir() / "sequences.spf";
  std::vector<SequenceRecord> records = {make_sequence(1, 6, 50), make_sequence(2, 1, 0), make_sequence(3, 0, 0),
                                         make_sequence(4, 2, kSparseFrameCapacity - 1)};
  ASSERT_TRUE(write_sequences(path, records)) << write_sequences(path, records).error().message;

  Result<std::vector<SequenceRecord>> read = read_all_sequences(path);
  ASSERT_TRUE(read) << read.error().message;
  ASSERT_EQ(read->size(), records.size());
  for (std::size_t i = 0; i < records.size(); ++i) test::expect_sequence_eq(records[i], (*read)[i]);
}

TEST(DatasetRoundTrip, PairsKeepEveryField) {
  const auto path = scratch_dir() / "pairs.spf";
  std::vector<PairRecord> records = {make_pair(0, 20), make_pair(1, 0), make_pair(2, kSparseFrameCapacity - 3)};
  const Status written = write_pairs(path, records);
  ASSERT_TRUE(written) << written.error().message;

  Result<std::vector<PairRecord>> read = read_all_pairs(path);
  ASSERT_TRUE(read) << read.error().message;
  ASSERT_EQ(read->size(), records.size());
  for (std::size_t i = 0; i < records.size(); ++i) test::expect_pair_eq(records[i], (*read)[i]);
}

TEST(DatasetRoundTrip, StreamingReaderEndsCleanlyAndStaysEnded) {
  const auto path = scratch_dir() / "pairs.spf";
  std::vector<PairRecord> records = {make_pair(5, 10), make_pair(6, 11)};
  ASSERT_TRUE(write_pairs(path, records));

  Result<DatasetReader> opened = DatasetReader::open(path);
  ASSERT_TRUE(opened) << opened.error().message;
  DatasetReader reader = std::move(opened).value();
  EXPECT_EQ(reader.kind(), DatasetKind::kPairs);
  PairRecord record;
  for (const PairRecord& expected : records) {
    Result<bool> more = reader.next(record);
    ASSERT_TRUE(more) << more.error().message;
    ASSERT_TRUE(*more);
    test::expect_pair_eq(expected, record);
  }
  for (int again = 0; again < 2; ++again) {
    Result<bool> more = reader.next(record);
    ASSERT_TRUE(more) << more.error().message;
    EXPECT_FALSE(*more);
  }
  EXPECT_EQ(reader.records_read(), 2u);
}

TEST(DatasetRoundTrip, EmptyFileHasNoRecords) {
  const auto path = scratch_dir() / "empty.spf";
  ASSERT_TRUE(write_sequences(path, {}));
  Result<std::vector<SequenceRecord>> read = read_all_sequences(path);
  ASSERT_TRUE(read) << read.error().message;
  EXPECT_TRUE(read->empty());
}

TEST(DatasetRoundTrip, SameRecordsGiveIdenticalBytes) {
  const auto dir = scratch_dir();
  const std::vector<SequenceRecord> sequences = {make_sequence(7, 3, 100), make_sequence(8, 2, 17)};
  const std::vector<PairRecord> pairs = {make_pair(9, 33)};
  ASSERT_TRUE(write_sequences(dir / "s1.spf", sequences));
  ASSERT_TRUE(write_sequences(dir / "s2.spf", sequences));
  ASSERT_TRUE(write_pairs(dir / "p1.spf", pairs));
  ASSERT_TRUE(write_pairs(dir / "p2.spf", pairs));
  EXPECT_EQ(test::read_bytes(dir / "s1.spf"), test::read_bytes(dir / "s2.spf"));
  EXPECT_EQ(test::read_bytes(dir / "p1.spf"), test::read_bytes(dir / "p2.spf"));

  // Rewriting what was read gives the same bytes again (nothing is lost or
  // made up on the way through).
  Result<std::vector<SequenceRecord>> read = read_all_sequences(dir / "s1.spf");
  ASSERT_TRUE(read);
  ASSERT_TRUE(write_sequences(dir / "s3.spf", *read));
  EXPECT_EQ(test::read_bytes(dir / "s1.spf"), test::read_bytes(dir / "s3.spf"));
}

TEST(DatasetRoundTrip, LeftOverCapacityIsNotWritten) {
  const auto dir = scratch_dir();
  SequenceRecord a = make_sequence(1, 1, 10);
  SequenceRecord b = a;
  // Junk past `count` is not part of the frame (nor of its checksum).
  b.frames[0].xyz[500][0] = 123.0f;
  b.frames[0].confidence[900] = 9;
  ASSERT_TRUE(write_sequences(dir / "a.spf", std::vector{a}));
  ASSERT_TRUE(write_sequences(dir / "b.spf", std::vector{b}));
  EXPECT_EQ(test::read_bytes(dir / "a.spf"), test::read_bytes(dir / "b.spf"));
  // The compact encoding: 10 points take 140 bytes, not the 57 KB of a full frame.
  EXPECT_LT(std::filesystem::file_size(dir / "a.spf"), 400u);
}

TEST(DatasetWriter, WritesPartialFileUntilClose) {
  const auto path = scratch_dir() / "seq.spf";
  auto partial = path;
  partial += ".partial";
  Result<DatasetWriter> created = DatasetWriter::create(path, DatasetKind::kSequences);
  ASSERT_TRUE(created) << created.error().message;
  DatasetWriter writer = std::move(created).value();
  ASSERT_TRUE(writer.append(make_sequence(1, 2, 5)));
  EXPECT_TRUE(std::filesystem::exists(partial));
  EXPECT_FALSE(std::filesystem::exists(path));

  // An unfinished file has no trailer: read under either name, it is truncated.
  Result<std::vector<SequenceRecord>> early = read_all_sequences(partial);
  ASSERT_FALSE(early);
  EXPECT_EQ(early.error().code, ErrorCode::kTruncated);

  ASSERT_TRUE(writer.close());
  EXPECT_FALSE(std::filesystem::exists(partial));
  EXPECT_TRUE(std::filesystem::exists(path));
  EXPECT_EQ(writer.records_written(), 1u);

  const Status after = writer.append(make_sequence(2, 1, 5));
  ASSERT_FALSE(after);
  EXPECT_EQ(after.error().code, ErrorCode::kInvalidArgument);
  EXPECT_FALSE(writer.close());
}

TEST(DatasetWriter, RefusesBadRecordsAndStaysUsable) {
  const auto path = scratch_dir() / "seq.spf";
  Result<DatasetWriter> created = DatasetWriter::create(path, DatasetKind::kSequences);
  ASSERT_TRUE(created);
  DatasetWriter writer = std::move(created).value();

  SequenceRecord unsealed = make_sequence(1, 2, 5);
  unsealed.frames[1].xyz[0][0] += 1.0f;
  Status s = writer.append(unsealed);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(s.error().message.find("seq.spf"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("frame 1"), std::string::npos) << s.error().message;

  SequenceRecord missing_pose = make_sequence(1, 2, 5);
  missing_pose.poses.pop_back();
  EXPECT_FALSE(writer.append(missing_pose));

  SequenceRecord nan_pose = make_sequence(1, 2, 5);
  nan_pose.poses[0].euler.yaw = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(writer.append(nan_pose));

  SequenceRecord nan_point = make_sequence(1, 1, 5);
  nan_point.frames[0].xyz[2][1] = std::numeric_limits<float>::infinity();
  seal(nan_point.frames[0]);
  EXPECT_FALSE(writer.append(nan_point));

  s = writer.append(make_pair(1, 5));
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(s.error().message.find("pairs"), std::string::npos) << s.error().message;

  // Nothing of the refused records reached the file.
  const SequenceRecord good = make_sequence(3, 2, 8);
  ASSERT_TRUE(writer.append(good));
  ASSERT_TRUE(writer.close());
  Result<std::vector<SequenceRecord>> read = read_all_sequences(path);
  ASSERT_TRUE(read) << read.error().message;
  ASSERT_EQ(read->size(), 1u);
  test::expect_sequence_eq(good, (*read)[0]);
}

TEST(DatasetWriter, ReportsAnUnwritableDirectory) {
  const auto path = scratch_dir() / "no_such_dir" / "x.spf";
  Result<DatasetWriter> created = DatasetWriter::create(path, DatasetKind::kPairs);
  ASSERT_FALSE(created);
  EXPECT_EQ(created.error().code, ErrorCode::kIo);
  EXPECT_NE(created.error().message.find("x.spf.partial"), std::string::npos) << created.error().message;
}

TEST(DatasetReader, OtherKindIsAClearError) {
  const auto dir = scratch_dir();
  ASSERT_TRUE(write_pairs(dir / "pairs.spf", std::vector{make_pair(1, 4)}));
  ASSERT_TRUE(write_sequences(dir / "seqs.spf", std::vector{make_sequence(1, 1, 4)}));

  Result<std::vector<SequenceRecord>> as_sequences = read_all_sequences(dir / "pairs.spf");
  ASSERT_FALSE(as_sequences);
  EXPECT_EQ(as_sequences.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(as_sequences.error().message.find("pairs.spf"), std::string::npos);
  EXPECT_NE(as_sequences.error().message.find("holds pairs, not sequences"), std::string::npos)
      << as_sequences.error().message;

  Result<std::vector<PairRecord>> as_pairs = read_all_pairs(dir / "seqs.spf");
  ASSERT_FALSE(as_pairs);
  EXPECT_EQ(as_pairs.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(as_pairs.error().message.find("holds sequences, not pairs"), std::string::npos) << as_pairs.error().message;

  // Asking wrongly does not spoil the reader.
  Result<DatasetReader> opened = DatasetReader::open(dir / "pairs.spf");
  ASSERT_TRUE(opened);
  DatasetReader reader = std::move(opened).value();
  SequenceRecord wrong;
  EXPECT_FALSE(reader.next(wrong));
  PairRecord right;
  Result<bool> more = reader.next(right);
  ASSERT_TRUE(more) << more.error().message;
  EXPECT_TRUE(*more);
}

TEST(DatasetReader, MissingFileIsIoError) {
  Result<DatasetReader> opened = DatasetReader::open(scratch_dir() / "absent.spf");
  ASSERT_FALSE(opened);
  EXPECT_EQ(opened.error().code, ErrorCode::kIo);
  EXPECT_NE(opened.error().message.find("absent.spf"), std::string::npos);
}

}  // namespace
}  // namespace sparseface
