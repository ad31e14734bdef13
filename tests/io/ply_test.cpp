#include "io/ply.h"

#include <gtest/gtest.h>

#include <string>

#include "io_test_support.h"

namespace sparseface {
namespace {

using test::read_bytes;
using test::scratch_dir;

std::string header_of(const std::vector<std::uint8_t>& bytes) {
  const std::string text(bytes.begin(), bytes.end());
  const std::size_t end = text.find("end_header\n");
  return end == std::string::npos ? std::string() : text.substr(0, end + 11);
}

TEST(Ply, PointsRoundTrip) {
  const auto path = scratch_dir() / "cloud.ply";
  const std::vector<Eigen::Vector3f> points = {{1.0f, -2.5f, 300.25f}, {0.0f, 0.0f, 0.0f}, {-1e-3f, 4e5f, -7.0f}};
  ASSERT_TRUE(write_ply(path, points));
  Result<std::vector<Eigen::Vector3f>> read = read_ply_points(path);
  ASSERT_TRUE(read) << read.error().message;
  EXPECT_EQ(*read, points);

  const std::vector<std::uint8_t> bytes = read_bytes(path);
  const std::string header = header_of(bytes);
  EXPECT_EQ(header.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  EXPECT_NE(header.find("element vertex 3\n"), std::string::npos);
  EXPECT_EQ(header.find("red"), std::string::npos);
  EXPECT_EQ(bytes.size(), header.size() + 3 * 12);
}

TEST(Ply, ColoursAreWrittenPerVertex) {
  const auto path = scratch_dir() / "coloured.ply";
  const std::vector<Eigen::Vector3f> points = {{1, 2, 3}, {4, 5, 6}};
  const std::vector<Rgb8> colors = {Rgb8{10, 20, 30}, Rgb8{200, 100, 0}};
  ASSERT_TRUE(write_ply(path, points, colors));
  Result<std::vector<Eigen::Vector3f>> read = read_ply_points(path);
  ASSERT_TRUE(read) << read.error().message;
  EXPECT_EQ(*read, points);

  const std::vector<std::uint8_t> bytes = read_bytes(path);
  const std::string header = header_of(bytes);
  EXPECT_NE(header.find("property uchar red\nproperty uchar green\nproperty uchar blue\n"), std::string::npos);
  ASSERT_EQ(bytes.size(), header.size() + 2 * 15);
  for (std::size_t i = 0; i < 2; ++i) {
    for (std::size_t c = 0; c < 3; ++c) EXPECT_EQ(bytes[header.size() + 15 * i + 12 + c], colors[i][c]);
  }
}

TEST(Ply, ColourCountMustMatch) {
  const std::vector<Eigen::Vector3f> points = {{1, 2, 3}, {4, 5, 6}};
  const std::vector<Rgb8> colors = {Rgb8{1, 2, 3}};
  const Status s = write_ply(scratch_dir() / "x.ply", points, colors);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
}

TEST(Ply, FrameIsColouredByFlags) {
  const auto path = scratch_dir() / "frame.ply";
  SparseFrame frame = test::make_frame(3, 4);
  frame.point_flags[0] = 0;
  frame.point_flags[1] = kPointNoisy;
  frame.point_flags[2] = kPointOccluder;
  frame.point_flags[3] = kPointNoisy | kPointOccluder;
  ASSERT_TRUE(write_ply(path, frame));

  Result<std::vector<Eigen::Vector3f>> read = read_ply_points(path);
  ASSERT_TRUE(read) << read.error().message;
  ASSERT_EQ(read->size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ((*read)[i], Eigen::Vector3f(frame.xyz[i][0], frame.xyz[i][1], frame.xyz[i][2]));
  }
  const std::vector<std::uint8_t> bytes = read_bytes(path);
  const std::size_t data = header_of(bytes).size();
  const auto color_at = [&](std::size_t i) {
    return Rgb8{bytes[data + 15 * i + 12], bytes[data + 15 * i + 13], bytes[data + 15 * i + 14]};
  };
  const Rgb8 grey = color_at(0), red = color_at(1), blue = color_at(2);
  EXPECT_TRUE(grey[0] == grey[1] && grey[1] == grey[2]);
  EXPECT_TRUE(red[0] > red[1] && red[0] > red[2]);
  EXPECT_TRUE(blue[2] > blue[0] && blue[2] > blue[1]);
  EXPECT_EQ(color_at(3), blue);
}

TEST(Ply, TruncatedDataIsReported) {
  const auto dir = scratch_dir();
  const std::vector<Eigen::Vector3f> points(10, Eigen::Vector3f(1, 2, 3));
  ASSERT_TRUE(write_ply(dir / "full.ply", points));
  std::vector<std::uint8_t> bytes = read_bytes(dir / "full.ply");
  for (std::size_t cut : {bytes.size() - 1, bytes.size() - 12, header_of(bytes).size(), std::size_t{30}}) {
    test::write_bytes(dir / "cut.ply", {bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(cut)});
    Result<std::vector<Eigen::Vector3f>> read = read_ply_points(dir / "cut.ply");
    ASSERT_FALSE(read) << "cut at " << cut;
    EXPECT_EQ(read.error().code, ErrorCode::kTruncated) << read.error().message;
    EXPECT_NE(read.error().message.find("cut.ply"), std::string::npos);
  }
}

TEST(Ply, ForeignFilesAreRefused) {
  const auto dir = scratch_dir();
  test::write_bytes(dir / "not.ply", {'h', 'e', 'l', 'l', 'o', '\n'});
  Result<std::vector<Eigen::Vector3f>> read = read_ply_points(dir / "not.ply");
  ASSERT_FALSE(read);
  EXPECT_EQ(read.error().code, ErrorCode::kCorrupt);

  const std::string ascii =
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n1 2 3\n";
  test::write_bytes(dir / "ascii.ply", {ascii.begin(), ascii.end()});
  read = read_ply_points(dir / "ascii.ply");
  ASSERT_FALSE(read);
  EXPECT_EQ(read.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(read.error().message.find("ascii"), std::string::npos) << read.error().message;
}

}  // namespace
}  // namespace sparseface
