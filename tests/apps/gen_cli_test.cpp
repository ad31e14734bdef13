// The sparseface executable: datasets are byte-identical across processes
// and thread counts, and bad input gives a clear message and a usable exit code.
#include <gtest/gtest.h>

#include "common/run_command.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "io/dataset_file.h"

namespace sparseface {
namespace {

using testing::CommandRun;
CommandRun run(const std::string& args) { return testing::run_sparseface(args); }

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

fs::path temp_dir(const std::string& name) {
  const fs::path dir = fs::path(SPARSEFACE_TEST_TMP) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(GenCli, RegistrationSetIsByteIdenticalAcrossProcessesAndThreadCounts) {
  const fs::path dir = temp_dir("gen_determinism");
  const CommandRun a = run("gen registration --set difficult --count 24 --threads 1 -q -o " + (dir / "a.sfd").string());
  const CommandRun b = run("gen registration --set difficult --count 24 --threads 2 -q -o " + (dir / "b.sfd").string());
  ASSERT_EQ(a.exit_code, 0) << a.output;
  ASSERT_EQ(b.exit_code, 0) << b.output;
  const std::string bytes = slurp(dir / "a.sfd");
  EXPECT_GT(bytes.size(), 24u * 2 * 700 * 14);
  EXPECT_EQ(bytes, slurp(dir / "b.sfd"));

  auto pairs = read_all_pairs(dir / "a.sfd");
  ASSERT_TRUE(pairs.ok()) << pairs.error().message;
  ASSERT_EQ(pairs->size(), 24u);
  EXPECT_EQ(pairs->front().identity_seed, 1'010'000u);
  EXPECT_EQ(pairs->front().target_index, 2u);
}

TEST(GenCli, ProtocolParametersAreOptions) {
  const fs::path dir = temp_dir("gen_options");
  const CommandRun r = run("gen sequences --count 2 --frames 3 --noise-sigma 0 -q -o " + (dir / "s.sfd").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto seqs = read_all_sequences(dir / "s.sfd");
  ASSERT_TRUE(seqs.ok()) << seqs.error().message;
  ASSERT_EQ(seqs->size(), 2u);
  EXPECT_EQ(seqs->front().frames.size(), 3u);
}

TEST(GenCli, RecognitionManifestHasTheProtocolCounts) {
  const fs::path dir = temp_dir("gen_recognition");
  const CommandRun r = run("gen recognition --set U -q -o " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("122 gallery, 627 probes, 143 identities"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir / "U.json"));
}

TEST(GenCli, MissingFaceModelExitsWithCode3AndSaysWhere) {
  const fs::path dir = temp_dir("gen_no_model");
  const CommandRun r = run("gen sequences --count 1 --facemodel /nonexistent/model -q -o " + (dir / "s.sfd").string());
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.output.find("/nonexistent/model"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "s.sfd"));
}

TEST(GenCli, BadOptionsExitWithUsageCode) {
  EXPECT_EQ(run("gen registration --set sideways -o x.sfd").exit_code, 2);
  EXPECT_EQ(run("no-such-command").exit_code, 2);
  const CommandRun help = run("gen registration --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("--noise-sigma"), std::string::npos);
}

TEST(DemoCli, WritesWhatItSays) {
  const fs::path dir = temp_dir("demo");
  const CommandRun r = run("demo --identities 1 -o " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name :
       {"identity_0_dense.ply", "identity_0_frame0.ply", "identity_0_sequence.ply", "identity_0_frame0_coordinates.png",
        "identity_0_sequence.sfd", "identity_0_sequence_drnet_fused.ply"}) {
    EXPECT_TRUE(fs::exists(dir / name)) << name;
    EXPECT_NE(r.output.find(name), std::string::npos) << name;
  }
  auto seq = read_all_sequences(dir / "identity_0_sequence.sfd");
  ASSERT_TRUE(seq.ok()) << seq.error().message;
  EXPECT_EQ(seq->front().frames.size(), 6u);
}

TEST(RecordCli, SimulatedRecordingIsDeterministicAndReplays) {
  const fs::path dir = temp_dir("record");
  const CommandRun a = run("record --frames 3 -q -o " + (dir / "a.sfd").string());
  const CommandRun b = run("record --frames 3 -q -o " + (dir / "b.sfd").string());
  ASSERT_EQ(a.exit_code, 0) << a.output;
  ASSERT_EQ(b.exit_code, 0) << b.output;
  EXPECT_EQ(slurp(dir / "a.sfd"), slurp(dir / "b.sfd"));
  auto frames = read_all_ir_frames(dir / "a.sfd");
  ASSERT_TRUE(frames.ok()) << frames.error().message;
  ASSERT_EQ(frames->size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ((*frames)[k]->sequence_number, k);
    EXPECT_EQ((*frames)[k]->width, 640u);
  }
}

}  // namespace
}  // namespace sparseface
