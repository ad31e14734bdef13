// `sparseface nn quantize`: a model and calibration file in, a model with
// its int8 section out and a per-layer report; bad input gives exit code 1
// with the file named, a bad command line 2.
#include <gtest/gtest.h>

#include "common/run_command.h"
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "nn/kernels/isa.h"
#include "nn/model_file.h"
#include "nn/nn_test_support.h"
#include "common/file_bytes.h"
#include "common/scratch_dir.h"

namespace sparseface {
namespace {

using testing::CommandRun;
CommandRun run_exe(const std::string& args, bool with_stderr = true) {
  return testing::run_sparseface(args,
                                 with_stderr ? testing::Streams::kStdoutAndStderr : testing::Streams::kStdoutOnly);
}

namespace fs = std::filesystem;

// The hand-made graph of every layer kind with its windowed average pool
// made a max pool (windowed average pooling has no int8 kernel).
nn::Model int8_runnable_model() {
  nn::Model m = nn::test::every_layer_model(5);
  m.layers[4].kind = nn::LayerKind::kMaxPool;
  return m;
}

class NnQuantizeCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = sparseface::testing::scratch_dir("apps");
    model_ = dir_ / "m.sfnn";
    calibration_ = dir_ / "calib.f32";
    const nn::Model m = int8_runnable_model();
    ASSERT_TRUE(nn::write_model(model_, m));
    std::mt19937 rng(9);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    std::vector<float> values(4 * m.tensors[0].elements());
    for (float& v : values) v = u(rng);
    std::ofstream f(calibration_, std::ios::binary);
    f.write(reinterpret_cast<const char*>(values.data()), static_cast<std::streamsize>(values.size() * sizeof(float)));
  }
  fs::path dir_, model_, calibration_;
};

TEST_F(NnQuantizeCli, WritesTheInt8SectionAndReportsEveryLayer) {
  const fs::path out = dir_ / "q.sfnn";
  const CommandRun r = run_exe("nn quantize -m " + model_.string() + " -c " + calibration_.string() + " -o " +
                                   out.string() + " --isa scalar --json",
                               false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  const nn::Model m = int8_runnable_model();
  ASSERT_EQ(j["layers"].size(), m.layers.size());
  ASSERT_EQ(j["output_cosines"].size(), 4u);
  for (const auto& c : j["output_cosines"]) EXPECT_GT(c.get<double>(), 0.99);
  Result<nn::Model> back = nn::read_model(out);
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_TRUE(back->quant.has_value());
  back->quant.reset();
  EXPECT_EQ(*back, m);  // the fp32 part is untouched
}

TEST_F(NnQuantizeCli, TableByDefault) {
  const CommandRun r = run_exe("nn quantize -m " + model_.string() + " -c " + calibration_.string() + " -o " +
                               (dir_ / "q.sfnn").string() + " --method percentile --percentile 99.9");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("fully_connected"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("output cosine int8 vs fp32 over 4 inputs"), std::string::npos) << r.output;
}

// --weight-bits 7: the JSON says so and no layer's weights go beyond 63;
// the layers with weights reach it (scale = max |w| / 63).
TEST_F(NnQuantizeCli, SevenBitWeights) {
  const CommandRun r = run_exe("nn quantize -m " + model_.string() + " -c " + calibration_.string() + " -o " +
                                   (dir_ / "q7.sfnn").string() + " --isa scalar --weight-bits 7 --json",
                               false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["weight_bits"].get<int>(), 7);
  int at_63 = 0;
  for (const auto& l : j["layers"]) {
    EXPECT_LE(l["weight_max"].get<int>(), 63) << l.dump();
    at_63 += l["weight_max"].get<int>() == 63;
  }
  EXPECT_GT(at_63, 0);
  const CommandRun table = run_exe("nn quantize -m " + model_.string() + " -c " + calibration_.string() + " -o " +
                                   (dir_ / "q7.sfnn").string() + " --weight-bits 7");
  ASSERT_EQ(table.exit_code, 0) << table.output;
  EXPECT_NE(table.output.find("weights: 7-bit"), std::string::npos) << table.output;
}

// --activation-bits 7 writes and reports 7-bit activations: the tensors
// convolutions read at codes up to 127 with the 7-bit scale (255 / 127 of the
// 8-bit one), the others at 255, in the file (format version 2) as in the
// report; the 8-bit file stays version 1.
TEST_F(NnQuantizeCli, SevenBitActivationsAreWrittenAndReported) {
  const std::string common = "nn quantize -m " + model_.string() + " -c " + calibration_.string() + " --isa scalar";
  const CommandRun eight = run_exe(common + " -o " + (dir_ / "a8.sfnn").string() + " --json", false);
  const CommandRun seven =
      run_exe(common + " -o " + (dir_ / "a7.sfnn").string() + " --activation-bits 7 --json", false);
  ASSERT_EQ(eight.exit_code, 0) << eight.output;
  ASSERT_EQ(seven.exit_code, 0) << seven.output;
  const nlohmann::json j8 = nlohmann::json::parse(eight.output), j7 = nlohmann::json::parse(seven.output);
  EXPECT_EQ(j7["activation_bits"].get<int>(), 7);
  const nn::Model m = int8_runnable_model();
  // The tensors a convolution reads, and a max pool's input and output when either is one (they share parameters).
  std::vector<bool> read_by_conv(m.tensors.size(), false);
  for (const nn::Layer& l : m.layers)
    if (l.kind == nn::LayerKind::kConv2d) read_by_conv[l.inputs[0]] = true;
  for (const nn::Layer& l : m.layers) {
    if (l.kind == nn::LayerKind::kMaxPool && (read_by_conv[l.output] || read_by_conv[l.inputs[0]]))
      read_by_conv[l.output] = read_by_conv[l.inputs[0]] = true;
  }
  int sevens = 0;
  ASSERT_EQ(j7["layers"].size(), j8["layers"].size());
  for (std::size_t i = 0; i < j7["layers"].size(); ++i) {
    const auto &l7 = j7["layers"][i], &l8 = j8["layers"][i];
    EXPECT_EQ(l8["max_code"].get<int>(), 255);
    const int code = l7["max_code"].get<int>();
    sevens += code == 127;
    EXPECT_EQ(code, read_by_conv[l7["output"].get<std::size_t>()] ? 127 : 255) << l7.dump();
    if (code == 127) {
      EXPECT_NEAR(l7["scale"].get<double>(), l8["scale"].get<double>() * 255.0 / 127.0,
                  1e-6 * l8["scale"].get<double>());
    }
  }
  EXPECT_GT(sevens, 0);
  for (const auto& c : j7["output_cosines"]) EXPECT_GT(c.get<double>(), 0.98);
  Result<nn::Model> file8 = nn::read_model(dir_ / "a8.sfnn"), file7 = nn::read_model(dir_ / "a7.sfnn");
  ASSERT_TRUE(file8 && file7);
  EXPECT_EQ(nn::format_version_for(*file8), 1u);
  EXPECT_EQ(testing::read_bytes(dir_ / "a7.sfnn")[8], 2);
  for (std::size_t i = 0; i < j7["layers"].size(); ++i) {
    const auto& l7 = j7["layers"][i];
    const nn::TensorQuant& q = file7->quant->tensors[l7["output"].get<std::size_t>()];
    EXPECT_EQ(q.max_code, l7["max_code"].get<int>());
    EXPECT_EQ(q.scale, l7["scale"].get<float>());
  }
  EXPECT_EQ(file7->weights, file8->weights);
  const CommandRun table = run_exe(common + " -o " + (dir_ / "a7.sfnn").string() + " --activation-bits 7");
  EXPECT_NE(table.output.find("activations: 7-bit"), std::string::npos) << table.output;
  EXPECT_EQ(run_exe(common + " -o x --activation-bits 6").exit_code, 2);
}

TEST_F(NnQuantizeCli, BadInputIsExitCodeOneWithTheFileNamed) {
  std::ofstream(dir_ / "short.f32", std::ios::binary) << "abc";
  CommandRun r = run_exe("nn quantize -m " + model_.string() + " -c " + (dir_ / "short.f32").string() + " -o " +
                         (dir_ / "q.sfnn").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("short.f32"), std::string::npos) << r.output;
  std::ofstream(dir_ / "bad.sfnn", std::ios::binary) << "SPFNNET";
  r = run_exe("nn quantize -m " + (dir_ / "bad.sfnn").string() + " -c " + calibration_.string() + " -o " +
              (dir_ / "q.sfnn").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("bad.sfnn"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "q.sfnn"));
}

// `nn info` on the fp32 model, its 8-bit and its 7-bit quantisations: the
// version each file was written as, the shapes, the layer count, and the
// int8 widths (per-channel symmetric weights always reach the top level:
// 127, or 63 with 7-bit weights; 7-bit activations on every tensor the file
// holds at 127); a cut file is exit code 1 with the file named.
TEST_F(NnQuantizeCli, InfoTellsWhatTheFileHolds) {
  const std::string quantize = "nn quantize -m " + model_.string() + " -c " + calibration_.string() + " --isa scalar";
  ASSERT_EQ(run_exe(quantize + " -o " + (dir_ / "i8.sfnn").string()).exit_code, 0);
  ASSERT_EQ(run_exe(quantize + " -o " + (dir_ / "i7.sfnn").string() + " --weight-bits 7 --activation-bits 7").exit_code,
            0);
  const nn::Model m = int8_runnable_model();
  const auto info = [&](const fs::path& p) {
    const CommandRun r = run_exe("nn info --json " + p.string(), false);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return nlohmann::json::parse(r.output);
  };
  const nlohmann::json f = info(model_), e = info(dir_ / "i8.sfnn"), s = info(dir_ / "i7.sfnn");
  for (const nlohmann::json* j : {&f, &e, &s}) {
    EXPECT_EQ((*j)["layers"].get<std::size_t>(), m.layers.size());
    EXPECT_EQ((*j)["parameters"].get<std::size_t>(), m.weights.size());
    EXPECT_EQ((*j)["input"], nlohmann::json({m.tensors[0].c, m.tensors[0].h, m.tensors[0].w}));
  }
  EXPECT_EQ(f["format_version"].get<int>(), 1);
  EXPECT_TRUE(f["int8"].is_null());
  EXPECT_EQ(e["format_version"].get<int>(), 1);
  EXPECT_EQ(e["int8"]["weight_max"].get<int>(), 127);
  EXPECT_EQ(e["int8"]["seven_bit_tensors"].get<int>(), 0);
  EXPECT_EQ(s["format_version"].get<int>(), 2);
  EXPECT_EQ(s["int8"]["weight_max"].get<int>(), 63);
  EXPECT_EQ(s["int8"]["weight_bits"].get<int>(), 7);
  Result<nn::Model> seven = nn::read_model(dir_ / "i7.sfnn");
  ASSERT_TRUE(seven);
  int at_127 = 0;
  for (const nn::TensorQuant& q : seven->quant->tensors) at_127 += q.max_code == 127;
  EXPECT_GT(at_127, 0);
  EXPECT_EQ(s["int8"]["seven_bit_tensors"].get<int>(), at_127);
  const CommandRun table = run_exe("nn info " + (dir_ / "i7.sfnn").string());
  EXPECT_NE(table.output.find("format version 2"), std::string::npos) << table.output;
  EXPECT_NE(table.output.find("weights 7-bit"), std::string::npos) << table.output;

  std::vector<std::uint8_t> bytes = testing::read_bytes(dir_ / "i7.sfnn");
  bytes.resize(bytes.size() / 2);
  testing::write_bytes(dir_ / "cut.sfnn", bytes);
  const CommandRun cut = run_exe("nn info " + (dir_ / "cut.sfnn").string());
  EXPECT_EQ(cut.exit_code, 1);
  EXPECT_NE(cut.output.find("cut.sfnn"), std::string::npos) << cut.output;
  EXPECT_EQ(run_exe("nn info").exit_code, 2);
}

TEST_F(NnQuantizeCli, BadCommandLineIsExitCodeTwo) {
  EXPECT_EQ(run_exe("nn quantize -m " + model_.string()).exit_code, 2);
  EXPECT_EQ(run_exe("nn quantize -m a -c b -o c --method entropy").exit_code, 2);
  EXPECT_EQ(run_exe("nn quantize -m a -c b -o c --weight-bits 6").exit_code, 2);
  EXPECT_EQ(run_exe("nn").exit_code, 2);
}

}  // namespace
}  // namespace sparseface

namespace sparseface {
namespace {

// The figures' shape, not their values (speed is measured, never asserted).
TEST(BenchNnCli, JsonHasARowPerPath) {
  const CommandRun r = run_exe("bench nn --only drnet_half_6x64 --repeats 1 --json", false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  // 8-bit weights: fp32, int8 per kernel path, and oneDNN's two int8 rows
  // when it was built; 7-bit ("_w7") and 7-bit with 7-bit activations
  // ("_w7a7"): the SIMD int8 paths and oneDNN's.
  const bool onednn = !j["onednn"].is_null();
  std::size_t eight = 0, seven = 0, seven_a7 = 0;
  for (const auto& row : j["rows"]) {
    const std::string network = row["network"].get<std::string>(), path = row["path"].get<std::string>();
    ASSERT_TRUE(network == "drnet_half_6x64" || network == "drnet_half_6x64_w7" || network == "drnet_half_6x64_w7a7")
        << network;
    (network == "drnet_half_6x64" ? eight : network == "drnet_half_6x64_w7" ? seven : seven_a7) += 1;
    EXPECT_NEAR(row["mmac"].get<double>(), 44.37, 0.01);  // train/nets.py's multiply_accumulates()
    EXPECT_GT(row["ms"].get<double>(), 0.0);
    if (path.rfind("onednn", 0) == 0) {
      EXPECT_TRUE(row["implementations"].is_object());
      EXPECT_TRUE(row["output_vs_ours"]["max_quanta"].is_number());
    }
    // Every convolution of the 7-bit network on avx2-madd's vpmaddubsw kernel.
    // (the 7-bit activations': the convolutions on ubsw_s16, the fully connected layer on ubsw).
    if (path == "ours_int8_avx2-madd") {
      if (network == "drnet_half_6x64_w7a7") {
        EXPECT_EQ(row["dot_kernels"].value("ubsw-s16", 0), 20) << row.dump();
        EXPECT_EQ(row["dot_kernels"].value("ubsw", 0), 1) << row.dump();
      } else {
        EXPECT_EQ(row["dot_kernels"].value(network == "drnet_half_6x64_w7" ? "ubsw" : "madd", 0), 21) << row.dump();
      }
    }
  }
  EXPECT_EQ(eight, 1 + available_isas().size() + (onednn ? 2 : 0));
  EXPECT_EQ(seven, available_isas().size() - 1 + (onednn ? 2 : 0));
  EXPECT_EQ(seven_a7, seven);
  if (isa_available(Isa::avx2_madd)) {
    EXPECT_GT(j["peak_gmacs"]["avx2-madd-ubsw"].get<double>(), 0.0);
    EXPECT_GT(j["peak_gmacs"]["avx2-madd-ubsw-s16"].get<double>(), 0.0);
  }
  if (onednn) {
    EXPECT_EQ(j["onednn"]["openmp_max_threads"], 1);
    EXPECT_EQ(j["onednn"]["process_threads_after"], j["onednn"]["process_threads_before"]);
  }
}

// --layers with --json: the per-layer table inside the JSON (it was printed as
// text before the JSON, which then did not parse). Needs oneDNN.
TEST(BenchNnCli, LayersGoIntoTheJson) {
  const CommandRun r =
      run_exe("bench nn --only drnet_half_6x64 --repeats 1 --weight-bits 7 --activation-bits 8 --layers --json", false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  if (j["onednn"].is_null()) GTEST_SKIP() << "built without libdnnl: --layers has nothing to compare with";
  ASSERT_EQ(j["layers"].size(), 1u);
  const nlohmann::json& net = j["layers"][0];
  EXPECT_EQ(net["network"], "drnet_half_6x64_w7");
  EXPECT_EQ(net["other"], "onednn");
  // The shipped DRNet's 33 layers and the input and output around them.
  ASSERT_EQ(net["layers"].size(), 34u);
  EXPECT_EQ(net["layers"].back()["layer"], "input+output");
  double mmac = 0;
  for (const auto& layer : net["layers"]) {
    mmac += layer["mmac"].get<double>();
    if (layer["mmac"].get<double>() > 0) {
      EXPECT_GT(layer["ours_us"].get<double>(), 0.0) << layer.dump();
    }
  }
  EXPECT_NEAR(mmac, 44.37, 0.01);  // the network's multiply-accumulates, layer by layer
  EXPECT_NEAR(net["total"]["mmac"].get<double>(), mmac, 1e-9);
}

// --png: the chart is written beside the JSON, and a path that cannot be
// written is a failure (exit 1) naming it.
TEST(BenchNnCli, PngChartIsWritten) {
  const auto dir = testing::scratch_dir("apps");
  const std::string png = (dir / "nn.png").string();
  const CommandRun r = run_exe(
      "bench nn --only drnet_half_6x64 --repeats 1 --weight-bits 8 --activation-bits 8 --json --png " + png, false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(nlohmann::json::accept(r.output)) << r.output;  // still only JSON on stdout
  const std::vector<std::uint8_t> bytes = testing::read_bytes(png);
  ASSERT_GT(bytes.size(), 1000u);
  EXPECT_EQ(bytes[1], 'P');
  const CommandRun bad = run_exe(
      "bench nn --only drnet_half_6x64 --repeats 1 --weight-bits 8 --activation-bits 8 "
      "--png " +
      (dir / "missing" / "nn.png").string());
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("missing"), std::string::npos) << bad.output;
}

TEST(BenchNnCli, WeightBitsSelectTheRows) {
  const CommandRun r = run_exe("bench nn --only drnet_half_6x64 --repeats 1 --weight-bits 8 --json", false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);  // named: a range over a temporary's member dangles
  for (const auto& row : j["rows"]) EXPECT_EQ(row["network"], "drnet_half_6x64");
  EXPECT_EQ(run_exe("bench nn --weight-bits 6").exit_code, 2);
}

// 7-bit activations: rows named _w7a7, every convolution on ubsw_s16 on an
// AVX2-only CPU (the fully connected layer reads the head's 8-bit tensor);
// never with 8-bit weights, and asked for alone with them, a usage error.
TEST(BenchNnCli, SevenBitActivationsAreRowsOfTheirOwn) {
  const CommandRun r =
      run_exe("bench nn --only drnet_half_6x64 --repeats 1 --weight-bits 8 7 --activation-bits 7 --json", false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  ASSERT_FALSE(j["rows"].empty());
  for (const auto& row : j["rows"]) {
    EXPECT_EQ(row["network"], "drnet_half_6x64_w7a7");
    if (row["path"] == "ours_int8_avx2-madd") {
      EXPECT_EQ(row["dot_kernels"]["ubsw-s16"], 20) << row.dump();
    }
  }
  const CommandRun eight = run_exe("bench nn --only drnet_half_6x64 --repeats 1 --weight-bits 8 --activation-bits 7");
  EXPECT_EQ(eight.exit_code, 2);
  EXPECT_NE(eight.output.find("7-bit weights"), std::string::npos) << eight.output;
}

}  // namespace
}  // namespace sparseface
