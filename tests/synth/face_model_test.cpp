// A missing, truncated or altered face model is refused with a clear message.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "synth/face_model.h"
#include "common/test_model.h"

namespace sparseface {
namespace {

namespace fs = std::filesystem;

class DamagedModel : public ::testing::Test {
 protected:
  void SetUp() override {
    source_ = resolve_facemodel_dir(std::nullopt);
    dir_ = fs::path(SPARSEFACE_TEST_TMP) /
           ("model_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    fs::copy_file(source_ / "ict_face_light.json", dir_ / "ict_face_light.json");
    fs::copy_file(source_ / "ict_face_light.bin", dir_ / "ict_face_light.bin");
    fs::permissions(dir_ / "ict_face_light.bin", fs::perms::owner_read | fs::perms::owner_write);
    fs::permissions(dir_ / "ict_face_light.json", fs::perms::owner_read | fs::perms::owner_write);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path source_, dir_;
};

TEST(FaceModel, LoadsTheSharedModel) {
  const FaceModel& m = testing::face_model();
  EXPECT_EQ(m.vertex_count, 14388u);
  EXPECT_EQ(m.triangle_count, 28552u);
  EXPECT_EQ(m.identity_modes, 100u);
  EXPECT_EQ(m.expression_count, 55u);
  EXPECT_EQ(m.nose_tip, 4841u);
  // The README's neutral nose tip.
  EXPECT_NEAR(m.neutral[3 * 4841 + 2], 130.9f, 0.05f);
}

TEST_F(DamagedModel, MissingDirectoryIsAnIoError) {
  auto m = load_face_model(dir_ / "nowhere");
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.error().code, ErrorCode::kIo);
  EXPECT_NE(m.error().message.find("SPARSEFACE_FACEMODEL"), std::string::npos);
}

TEST_F(DamagedModel, TruncatedBinaryIsRefused) {
  fs::resize_file(dir_ / "ict_face_light.bin", fs::file_size(dir_ / "ict_face_light.bin") - 1000);
  auto m = load_face_model(dir_);
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.error().code, ErrorCode::kTruncated);
  EXPECT_NE(m.error().message.find("ict_face_light.bin"), std::string::npos);
}

TEST_F(DamagedModel, OneAlteredByteFailsTheHash) {
  {
    std::fstream f(dir_ / "ict_face_light.bin", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(20'000'000);
    char c = 0;
    f.read(&c, 1);
    c = static_cast<char>(c ^ 0x10);
    f.seekp(20'000'000);
    f.write(&c, 1);
  }
  auto m = load_face_model(dir_);
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(m.error().message.find("SHA-256"), std::string::npos);
}

TEST_F(DamagedModel, MalformedJsonIsRefused) {
  std::ofstream(dir_ / "ict_face_light.json") << "{ \"format\": \"ict-face-light-v1\", \"vertex_count\": ";
  auto m = load_face_model(dir_);
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(m.error().message.find("JSON"), std::string::npos);
}

TEST_F(DamagedModel, WrongFormatIsAVersionError) {
  std::ofstream(dir_ / "ict_face_light.json") << "{ \"format\": \"ict-face-light-v9\" }";
  auto m = load_face_model(dir_);
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.error().code, ErrorCode::kVersion);
}

}  // namespace
}  // namespace sparseface
