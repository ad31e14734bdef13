// The int8 executor against the fp32 one on PyTorch-exported networks
// (calibrated here on seeded random inputs, measured on others), bit
// identity between every available kernel path, and its refusals.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <random>

#include "nn/int8_network.h"
#include "nn/model_file.h"
#include "nn/network.h"
#include "nn/quantize.h"
#include "nn_test_support.h"
#include "torch_fixtures.h"

namespace sparseface::nn {
namespace {

std::vector<float> random_inputs(const TensorShape& shape, std::size_t n, float range, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-range, range);
  std::vector<float> v(shape.elements() * n);
  for (float& x : v) x = u(rng);
  return v;
}

double cosine(std::span<const float> a, std::span<const float> b) {
  double dot = 0, aa = 0, bb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    dot += double{a[i]} * double{b[i]};
    aa += double{a[i]} * double{a[i]};
    bb += double{b[i]} * double{b[i]};
  }
  return dot / std::sqrt(aa * bb);
}

struct Quantized {
  Model model;
  float input_range;
};

Quantized quantized_fixture(const std::string& name, RangeMethod method = RangeMethod::kMinMax, int weight_bits = 8,
                            int activation_bits = 8) {
  Result<Model> m = read_model(test::torch_fixture(name).model);
  EXPECT_TRUE(m) << m.error().message;
  const float range = name == "drnet" ? 100.0f : 1.0f;  // as the fixture's input (torch_fixtures.h)
  const std::vector<float> calibration = random_inputs(m->tensors[0], 16, range, 100);
  Result<QuantParams> q = calibrate(*m, calibration, CalibrationOptions{method, 99.99, weight_bits, activation_bits});
  EXPECT_TRUE(q) << q.error().message;
  m->quant = *q;
  return {*m, range};
}

// Tolerance of the int8 path: output cosine against fp32 on inputs it was
// not calibrated on (random-weight networks, random inputs), with 8-bit and
// with 7-bit weights (and activations) alike. The bound is about twice the
// worst measured distance from 1, so that a regression fails (the measured
// cosines: bench/README.md, "Margins of the tests").
constexpr double kMinCosine = 0.9998;

void expect_close_to_fp32(const std::string& name, RangeMethod method, int weight_bits = 8) {
  const Quantized q = quantized_fixture(name, method, weight_bits);
  Result<Network> fp32 = Network::create(q.model);
  Result<Int8Network> int8 = Int8Network::create(q.model);
  ASSERT_TRUE(fp32 && int8) << (int8 ? "" : int8.error().message);
  const std::vector<float> inputs = random_inputs(q.model.tensors[0], 8, q.input_range, 200);
  const std::size_t per = q.model.tensors[0].elements();
  double worst = 1.0;
  for (std::size_t k = 0; k < 8; ++k) {
    const std::span<const float> x = std::span(inputs).subspan(k * per, per);
    const std::vector<float> want((*fp32->run(x)).begin(), (*fp32->run(x)).end());
    Result<std::span<const float>> got = int8->run(x);
    ASSERT_TRUE(got);
    worst = std::min(worst, cosine(*got, want));
  }
  EXPECT_GE(worst, kMinCosine) << name;
  ::testing::Test::RecordProperty("worst_cosine", std::to_string(worst));
  std::printf("%s (%s, %d-bit weights): worst output cosine int8 vs fp32 over 8 inputs: %.6f\n", name.c_str(),
              method == RangeMethod::kMinMax ? "minmax" : "percentile", weight_bits, worst);
}

TEST(NetworkInt8, DrnetCloseToFp32) { expect_close_to_fp32("drnet", RangeMethod::kMinMax); }
TEST(NetworkInt8, DrnetPercentileCloseToFp32) { expect_close_to_fp32("drnet", RangeMethod::kPercentile); }
TEST(NetworkInt8, FrnetEmbeddingCloseToFp32) { expect_close_to_fp32("frnet", RangeMethod::kMinMax); }
TEST(NetworkInt8, DrnetSevenBitWeightsCloseToFp32) { expect_close_to_fp32("drnet", RangeMethod::kMinMax, 7); }
TEST(NetworkInt8, FrnetSevenBitWeightsCloseToFp32) { expect_close_to_fp32("frnet", RangeMethod::kMinMax, 7); }

// --weight-bits 7: every int8 weight in [-63, 63], and each channel's
// largest |w| at 63 (the scale is max |w| / 63), so that the AVX2-only path
// runs every convolution on its vpmaddubsw kernel; 8 bits reach 127.
TEST(Calibration, SevenBitWeightsLieWithinPlusMinus63) {
  for (int bits : {7, 8}) {
    const Quantized q = quantized_fixture("drnet", RangeMethod::kMinMax, bits);
    const int levels = weight_levels(bits);
    for (std::size_t i = 0; i < q.model.layers.size(); ++i) {
      const Layer& l = q.model.layers[i];
      if (l.weight_count == 0) continue;
      const std::span<const float> scales = q.model.quant->weight_scales[i];
      const std::vector<std::int8_t> w =
          quantize_weights(std::span(q.model.weights).subspan(l.weight_offset, l.weight_count), scales);
      const std::size_t per = w.size() / scales.size();
      for (std::size_t o = 0; o < scales.size(); ++o) {
        int peak = 0;
        for (std::size_t k = 0; k < per; ++k) peak = std::max(peak, std::abs(int{w[o * per + k]}));
        EXPECT_EQ(peak, levels) << bits << " bits, layer " << i << " channel " << o;
      }
    }
    if (bits == 7 && isa_available(Isa::avx2_madd)) {
      Result<Int8Network> net = Int8Network::create(q.model, Isa::avx2_madd);
      ASSERT_TRUE(net) << net.error().message;
      for (const PackedConv& c : net->convolutions()) EXPECT_EQ(c.dot_kernel(), DotKernel::ubsw);
    }
  }
}

// NetworkOptions::weight_bits re-derives the weights at load from the fp32
// ones: 8 on an 8-bit-calibrated model changes no byte (the same scales as
// the calibration's), 7 gives exactly the network a 7-bit calibration gives
// (same activations, same weights), and other widths are refused.
TEST(NetworkInt8, WeightBitsAtLoadEqualTheCalibratedWidths) {
  const Quantized q8 = quantized_fixture("drnet", RangeMethod::kMinMax, 8);
  const Quantized q7 = quantized_fixture("drnet", RangeMethod::kMinMax, 7);
  const std::vector<float> inputs = random_inputs(q8.model.tensors[0], 2, q8.input_range, 300);
  const std::size_t per = q8.model.tensors[0].elements();
  Result<Int8Network> file8 = Int8Network::create(q8.model);
  Result<Int8Network> load8 = Int8Network::create(q8.model, NetworkOptions{.weight_bits = 8});
  Result<Int8Network> file7 = Int8Network::create(q7.model);
  Result<Int8Network> load7 = Int8Network::create(q8.model, NetworkOptions{.weight_bits = 7});
  Result<Network> fp32 = Network::create(q8.model);
  ASSERT_TRUE(file8 && load8 && file7 && load7 && fp32);
  for (std::size_t k = 0; k < 2; ++k) {
    const std::span<const float> x = std::span(inputs).subspan(k * per, per);
    const std::vector<float> a((*file8->run(x)).begin(), (*file8->run(x)).end());
    EXPECT_EQ(a, std::vector<float>((*load8->run(x)).begin(), (*load8->run(x)).end()));
    const std::vector<float> b((*file7->run(x)).begin(), (*file7->run(x)).end());
    EXPECT_EQ(b, std::vector<float>((*load7->run(x)).begin(), (*load7->run(x)).end()));
    EXPECT_NE(a, b);  // the widths differ somewhere
    // Both widths against the fp32 network (the ground truth the two load
    // paths share nothing with): the tolerance of expect_close_to_fp32.
    const std::vector<float> want((*fp32->run(x)).begin(), (*fp32->run(x)).end());
    EXPECT_GE(cosine(a, want), kMinCosine);
    EXPECT_GE(cosine(b, want), kMinCosine);
  }
  if (isa_available(Isa::avx2_madd)) {
    Result<Int8Network> net = Int8Network::create(q8.model, Isa::avx2_madd, NetworkOptions{.weight_bits = 7});
    ASSERT_TRUE(net);
    for (const PackedConv& c : net->convolutions()) EXPECT_EQ(c.dot_kernel(), DotKernel::ubsw);
  }
  for (int bits : {6, 9, -1}) {
    Result<Int8Network> bad = Int8Network::create(q8.model, NetworkOptions{.weight_bits = bits});
    ASSERT_FALSE(bad) << bits;
    EXPECT_EQ(bad.error().code, ErrorCode::kInvalidArgument);
  }
}

// SPARSEFACE_NN_WEIGHT_BITS does for the executor what
// NetworkOptions::weight_bits does; explicit options win; a bad value is an
// error naming the variable.
TEST(NetworkInt8, WeightBitsFromTheEnvironment) {
  const Quantized q8 = quantized_fixture("drnet", RangeMethod::kMinMax, 8);
  const std::vector<float> x = random_inputs(q8.model.tensors[0], 1, q8.input_range, 301);
  auto output = [&](Result<Int8Network>& net) {
    EXPECT_TRUE(net) << (net ? "" : net.error().message);
    return std::vector<float>((*net->run(x)).begin(), (*net->run(x)).end());
  };
  Result<Int8Network> seven = Int8Network::create(q8.model, NetworkOptions{.weight_bits = 7});
  Result<Int8Network> eight = Int8Network::create(q8.model, NetworkOptions{.weight_bits = 8});
  const std::vector<float> want7 = output(seven), want8 = output(eight);
  ASSERT_EQ(setenv("SPARSEFACE_NN_WEIGHT_BITS", "7", 1), 0);
  Result<Int8Network> from_env = Int8Network::create(q8.model);
  Result<Int8Network> explicit8 = Int8Network::create(q8.model, NetworkOptions{.weight_bits = 8});
  EXPECT_EQ(output(from_env), want7);
  EXPECT_EQ(output(explicit8), want8);
  ASSERT_EQ(setenv("SPARSEFACE_NN_WEIGHT_BITS", "6", 1), 0);
  Result<Int8Network> bad = Int8Network::create(q8.model);
  unsetenv("SPARSEFACE_NN_WEIGHT_BITS");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("SPARSEFACE_NN_WEIGHT_BITS"), std::string::npos) << bad.error().message;
  Result<Int8Network> unset = Int8Network::create(q8.model);
  EXPECT_EQ(output(unset), want8);
}

TEST(Calibration, WeightBitsOtherThanSevenOrEightAreRefused) {
  Result<Model> m = read_model(test::torch_fixture("drnet").model);
  ASSERT_TRUE(m);
  const std::vector<float> calibration = random_inputs(m->tensors[0], 1, 100.0f, 100);
  for (int bits : {0, 6, 9, 16}) {
    Result<QuantParams> q = calibrate(*m, calibration, CalibrationOptions{RangeMethod::kMinMax, 99.99, bits});
    ASSERT_FALSE(q) << bits;
    EXPECT_EQ(q.error().code, ErrorCode::kInvalidArgument);
  }
}

// The report shows the levels each layer's weights use.
TEST(Calibration, ErrorReportShowsTheWeightLevels) {
  for (int bits : {7, 8}) {
    const Quantized q = quantized_fixture("drnet", RangeMethod::kMinMax, bits);
    const std::vector<float> inputs = random_inputs(q.model.tensors[0], 1, q.input_range, 400);
    Result<QuantizationReport> r = measure_quantization_error(q.model, inputs, Isa::scalar);
    ASSERT_TRUE(r) << r.error().message;
    for (const LayerError& e : r->layers) {
      const Layer& l = q.model.layers[e.layer];
      const bool float_head =
          l.kind == LayerKind::kFullyConnected &&
          std::find(q.model.outputs.begin(), q.model.outputs.end(), l.output) != q.model.outputs.end();
      EXPECT_EQ(e.weight_max, l.weight_count > 0 && !float_head ? weight_levels(bits) : 0) << "layer " << e.layer;
    }
  }
}

TEST(NetworkInt8, EveryIsaGivesTheSameBytes) {
  const Quantized q = quantized_fixture("drnet");
  const std::vector<float> input = random_inputs(q.model.tensors[0], 1, q.input_range, 300);
  Result<Int8Network> reference = Int8Network::create(q.model, Isa::scalar, NetworkOptions{.keep_every_tensor = true});
  ASSERT_TRUE(reference);
  ASSERT_TRUE(reference->run(input));
  for (Isa isa : available_isas()) {
    Result<Int8Network> net = Int8Network::create(q.model, isa, NetworkOptions{.keep_every_tensor = true});
    ASSERT_TRUE(net) << to_string(isa) << ": " << net.error().message;
    ASSERT_TRUE(net->run(input));
    for (std::size_t t = 0; t < q.model.tensors.size(); ++t) {
      const std::span<const std::uint8_t> a = reference->tensor(t), b = net->tensor(t);
      ASSERT_TRUE(std::equal(a.begin(), a.end(), b.begin())) << to_string(isa) << " differs at tensor " << t;
    }
    const std::span<const float> a = reference->output(0), b = net->output(0);
    EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin())) << to_string(isa);
  }
  std::printf("compared %zu kernel path(s) against scalar\n", available_isas().size());
}

// The tensors a convolution reads, and (max pooling shares its parameters)
// a max pool's input when its output is one of them.
std::vector<bool> read_by_a_convolution(const Model& m) {
  std::vector<bool> read(m.tensors.size(), false);
  for (const Layer& l : m.layers)
    if (l.kind == LayerKind::kConv2d) read[l.inputs[0]] = true;
  for (const Layer& l : m.layers)
    if (l.kind == LayerKind::kMaxPool && read[l.output]) read[l.inputs[0]] = true;
  return read;
}

// NetworkOptions::activation_bits 7: the tensors convolutions read over the
// same calibrated range in [0, 127], the others (read by adds, pools and
// fully connected layers only) at 8 bits. Checked: every code of every
// 7-bit tensor within 127 (each layer's clamp, the input's), the same bytes
// on every path (on avx2-madd with 7-bit weights every convolution on
// ubsw_s16, whose exactness needs those codes; the fully connected layers,
// on 8-bit inputs, not), and the fp32 network's output within the int8
// tolerance.
TEST(NetworkInt8, SevenBitActivationsStayWithin127OnEveryPath) {
  const Quantized q = quantized_fixture("drnet");
  Result<Network> fp32 = Network::create(q.model);
  ASSERT_TRUE(fp32);
  const NetworkOptions seven{.keep_every_tensor = true, .weight_bits = 7, .activation_bits = 7};
  Result<Int8Network> reference = Int8Network::create(q.model, Isa::scalar, seven);
  ASSERT_TRUE(reference) << reference.error().message;
  const std::vector<bool> seven_bit = read_by_a_convolution(q.model);
  std::size_t eight_bit_tensors = 0;
  for (std::size_t t = 0; t < q.model.tensors.size(); ++t) {
    ASSERT_EQ(reference->tensor_quant(t).max_code, seven_bit[t] ? 127 : 255) << t;
    eight_bit_tensors += !seven_bit[t];
  }
  EXPECT_TRUE(seven_bit[0]);         // the stem reads the input
  EXPECT_GT(eight_bit_tensors, 8u);  // each block's second convolution's output, the head's tensors
  std::size_t conv2d_layers = 0;
  for (const Layer& l : q.model.layers) conv2d_layers += l.kind == LayerKind::kConv2d;
  for (std::uint32_t seed : {500u, 501u, 502u}) {
    // Inputs beyond the calibrated range too (x 1.5), so that the clamps act.
    const std::vector<float> input = random_inputs(q.model.tensors[0], 1, 1.5f * q.input_range, seed);
    ASSERT_TRUE(reference->run(input));
    std::size_t at_127 = 0;
    for (std::size_t t = 0; t < q.model.tensors.size(); ++t) {
      if (!seven_bit[t]) continue;
      for (std::uint8_t v : reference->tensor(t)) {
        ASSERT_LE(v, 127) << "tensor " << t;
        at_127 += v == 127;
      }
    }
    EXPECT_GT(at_127, 0u);  // the inputs beyond the range reach the top
    const std::vector<float> ours(reference->output(0).begin(), reference->output(0).end());
    for (Isa isa : available_isas()) {
      Result<Int8Network> net = Int8Network::create(q.model, isa, seven);
      ASSERT_TRUE(net) << to_string(isa) << ": " << net.error().message;
      ASSERT_TRUE(net->run(input));
      for (std::size_t t = 0; t < q.model.tensors.size(); ++t) {
        const std::span<const std::uint8_t> a = reference->tensor(t), b = net->tensor(t);
        ASSERT_TRUE(std::equal(a.begin(), a.end(), b.begin())) << to_string(isa) << " differs at tensor " << t;
      }
      if (isa == Isa::avx2_madd) {
        std::size_t s16 = 0;
        for (const PackedConv& c : net->convolutions()) s16 += c.dot_kernel() == DotKernel::ubsw_s16;
        EXPECT_EQ(s16, conv2d_layers);
      }
    }
    // Within the calibrated range, against fp32.
    const std::vector<float> x = random_inputs(q.model.tensors[0], 1, q.input_range, seed + 10);
    ASSERT_TRUE(reference->run(x));
    const std::vector<float> a(reference->output(0).begin(), reference->output(0).end());
    const std::vector<float> want((*fp32->run(x)).begin(), (*fp32->run(x)).end());
    EXPECT_GE(cosine(a, want), kMinCosine) << "seed " << seed;
    std::printf("7-bit weights and activations: output cosine %.6f against fp32\n", cosine(a, want));
  }
}

// The 7-bit parameters keep the 8-bit range within half a 7-bit step at
// each end, and 8 (or 0) keeps the file's parameters: the same bytes.
TEST(NetworkInt8, ActivationBitsKeepTheRangeAndEightChangesNothing) {
  for (const TensorQuant q8 :
       {TensorQuant{0.02f, 0}, TensorQuant{0.5f, 128}, TensorQuant{1e-3f, 255}, TensorQuant{0.1f, 77}}) {
    const TensorQuant q7 = activation_quant_7bit(q8);
    const double lo8 = -q8.zero_point * double{q8.scale}, hi8 = (255 - q8.zero_point) * double{q8.scale};
    const double lo7 = -q7.zero_point * double{q7.scale}, hi7 = (127 - q7.zero_point) * double{q7.scale};
    EXPECT_NEAR(lo7, lo8, 0.5 * double{q7.scale} * 1.0001);
    EXPECT_NEAR(hi7, hi8, 0.5 * double{q7.scale} * 1.0001);
    EXPECT_GE(q7.zero_point, 0);
    EXPECT_LE(q7.zero_point, 127);
  }
  const Quantized q = quantized_fixture("drnet");
  const std::vector<float> x = random_inputs(q.model.tensors[0], 1, q.input_range, 510);
  Result<Int8Network> file = Int8Network::create(q.model, Isa::scalar);
  Result<Int8Network> eight = Int8Network::create(q.model, Isa::scalar, NetworkOptions{.activation_bits = 8});
  Result<Int8Network> seven = Int8Network::create(q.model, Isa::scalar, NetworkOptions{.activation_bits = 7});
  ASSERT_TRUE(file && eight && seven);
  for (std::size_t t = 0; t < q.model.tensors.size(); ++t) {
    EXPECT_EQ(file->tensor_quant(t).max_code, 255);
    EXPECT_EQ(eight->tensor_quant(t).max_code, 255);
    EXPECT_EQ(file->tensor_quant(t), q.model.quant->tensors[t]);
    const TensorQuant& stored = q.model.quant->tensors[t];
    EXPECT_EQ(seven->tensor_quant(t), seven->tensor_quant(t).max_code == 127 ? activation_quant_7bit(stored) : stored);
  }
  const std::vector<float> a((*file->run(x)).begin(), (*file->run(x)).end());
  EXPECT_EQ(a, std::vector<float>((*eight->run(x)).begin(), (*eight->run(x)).end()));
  EXPECT_NE(a, std::vector<float>((*seven->run(x)).begin(), (*seven->run(x)).end()));
  for (int bits : {6, 9, -1}) {
    Result<Int8Network> bad = Int8Network::create(q.model, NetworkOptions{.activation_bits = bits});
    ASSERT_FALSE(bad) << bits;
    EXPECT_EQ(bad.error().code, ErrorCode::kInvalidArgument);
  }
}

// A model quantised with 7-bit activations (CalibrationOptions, as
// `sparseface nn quantize --activation-bits 7` writes it) carries them in
// its file (format version 2) and runs, with no option, byte for byte as the
// 8-bit file does with activation_bits = 7, on every path; 8 does not widen
// it, and an 8-bit file is still written as version 1.
TEST(NetworkInt8, SevenBitActivationsInTheFileRunAsTheOptionDoes) {
  const Quantized q8 = quantized_fixture("drnet", RangeMethod::kMinMax, 7);
  const Quantized q7 = quantized_fixture("drnet", RangeMethod::kMinMax, 7, 7);
  const Model& m = q7.model;
  const std::vector<bool> seven_bit = read_by_a_convolution(m);
  for (std::size_t t = 0; t < m.tensors.size(); ++t) {
    const TensorQuant& stored8 = q8.model.quant->tensors[t];
    EXPECT_EQ(m.quant->tensors[t], seven_bit[t] ? activation_quant_7bit(stored8) : stored8) << t;
  }
  EXPECT_EQ(format_version_for(q8.model), 1u);
  EXPECT_EQ(format_version_for(m), 2u);
  Result<std::vector<std::uint8_t>> bytes = encode_model(m);
  ASSERT_TRUE(bytes);
  EXPECT_EQ((*bytes)[8], 2);  // the header's version
  Result<Model> back = decode_model(*bytes, "seven-bit");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(*back, m);

  const NetworkOptions seven{.keep_every_tensor = true, .activation_bits = 7};
  Result<Int8Network> reference = Int8Network::create(q8.model, Isa::scalar, seven);
  ASSERT_TRUE(reference);
  const std::vector<float> x = random_inputs(m.tensors[0], 1, 1.5f * q8.input_range, 520);
  ASSERT_TRUE(reference->run(x));
  for (Isa isa : available_isas()) {
    for (int bits : {0, 7, 8}) {
      Result<Int8Network> net =
          Int8Network::create(*back, isa, NetworkOptions{.keep_every_tensor = true, .activation_bits = bits});
      ASSERT_TRUE(net) << to_string(isa) << ": " << net.error().message;
      ASSERT_TRUE(net->run(x));
      for (std::size_t t = 0; t < m.tensors.size(); ++t) {
        ASSERT_EQ(net->tensor_quant(t), reference->tensor_quant(t))
            << to_string(isa) << " bits " << bits << " tensor " << t;
        const std::span<const std::uint8_t> a = reference->tensor(t), b = net->tensor(t);
        ASSERT_TRUE(std::equal(a.begin(), a.end(), b.begin())) << to_string(isa) << " differs at tensor " << t;
      }
      if (isa == Isa::avx2_madd) {  // every convolution on the kernel that needs codes <= 127
        std::size_t s16 = 0, conv2d_layers = 0;
        for (const PackedConv& c : net->convolutions()) s16 += c.dot_kernel() == DotKernel::ubsw_s16;
        for (const Layer& l : m.layers) conv2d_layers += l.kind == LayerKind::kConv2d;
        EXPECT_EQ(s16, conv2d_layers);
      }
    }
  }
  const std::vector<float> calibration = random_inputs(m.tensors[0], 2, q8.input_range, 100);
  for (int bits : {6, 9})
    EXPECT_FALSE(calibrate(m, calibration, CalibrationOptions{RangeMethod::kMinMax, 99.99, 7, bits}));
}

// SPARSEFACE_NN_ACTIVATION_BITS as SPARSEFACE_NN_WEIGHT_BITS.
TEST(NetworkInt8, ActivationBitsFromTheEnvironment) {
  const Quantized q = quantized_fixture("drnet");
  ASSERT_EQ(setenv("SPARSEFACE_NN_ACTIVATION_BITS", "7", 1), 0);
  Result<Int8Network> from_env = Int8Network::create(q.model);
  Result<Int8Network> explicit8 = Int8Network::create(q.model, NetworkOptions{.activation_bits = 8});
  ASSERT_EQ(setenv("SPARSEFACE_NN_ACTIVATION_BITS", "5", 1), 0);
  Result<Int8Network> bad = Int8Network::create(q.model);
  unsetenv("SPARSEFACE_NN_ACTIVATION_BITS");
  ASSERT_TRUE(from_env && explicit8);
  EXPECT_EQ(from_env->tensor_quant(0).max_code, 127);
  EXPECT_EQ(explicit8->tensor_quant(0).max_code, 255);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("SPARSEFACE_NN_ACTIVATION_BITS"), std::string::npos) << bad.error().message;
}

TEST(NetworkInt8, ModelWithoutInt8SectionIsRefused) {
  Result<Model> m = read_model(test::torch_fixture("drnet").model);
  ASSERT_TRUE(m);
  Result<Int8Network> net = Int8Network::create(*m, Isa::scalar);
  ASSERT_FALSE(net);
  EXPECT_EQ(net.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(net.error().message.find("no int8 section"), std::string::npos);
}

TEST(NetworkInt8, WindowedAveragePoolIsRefused) {
  Model m = test::every_layer_model();
  m.quant = test::some_quant(m);
  m.quant->tensors[2] = m.quant->tensors[1];  // max pool keeps its input's parameters
  m.quant->tensors[7] = m.quant->tensors[6];  // so does flatten
  Result<Int8Network> net = Int8Network::create(m, Isa::scalar);
  ASSERT_FALSE(net);
  EXPECT_NE(net.error().message.find("average pooling"), std::string::npos) << net.error().message;
}

TEST(Calibration, RangesHoldZeroAndPoolsKeepTheirInput) {
  const Quantized q = quantized_fixture("drnet");
  const QuantParams& p = *q.model.quant;
  for (std::size_t i = 0; i < q.model.layers.size(); ++i) {
    const Layer& l = q.model.layers[i];
    if (l.kind == LayerKind::kMaxPool || l.kind == LayerKind::kFlatten) {
      EXPECT_EQ(p.tensors[l.output], p.tensors[l.inputs[0]]) << "layer " << i;
    }
    if (l.relu) {
      EXPECT_EQ(p.tensors[l.output].zero_point, 0) << "layer " << i << ": ReLU output starts at 0";
    }
  }
  for (const TensorQuant& t : p.tensors) {
    EXPECT_GT(t.scale, 0.0f);
    EXPECT_GE(t.zero_point, 0);
    EXPECT_LE(t.zero_point, 255);
  }
  // Input in +-100: scale about 200 / 255, zero point about the middle.
  EXPECT_NEAR(p.tensors[0].scale, 200.0f / 255.0f, 0.01f);
  EXPECT_NEAR(p.tensors[0].zero_point, 128, 2);
}

TEST(Calibration, PercentileRangesAreNoWiderThanMinMax) {
  const Quantized a = quantized_fixture("drnet", RangeMethod::kMinMax);
  const Quantized b = quantized_fixture("drnet", RangeMethod::kPercentile);
  int narrower = 0;
  for (std::size_t t = 0; t < a.model.tensors.size(); ++t) {
    EXPECT_LE(b.model.quant->tensors[t].scale, a.model.quant->tensors[t].scale * 1.0001f) << "tensor " << t;
    if (b.model.quant->tensors[t].scale < a.model.quant->tensors[t].scale * 0.99f) ++narrower;
  }
  EXPECT_GT(narrower, 0);
}

TEST(Calibration, ErrorReportNamesEveryLayer) {
  const Quantized q = quantized_fixture("drnet");
  const std::vector<float> inputs = random_inputs(q.model.tensors[0], 2, q.input_range, 400);
  Result<QuantizationReport> r = measure_quantization_error(q.model, inputs, Isa::scalar);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->layers.size(), q.model.layers.size());
  ASSERT_EQ(r->output_cosines.size(), 2u);
  for (const LayerError& e : r->layers) {
    EXPECT_GT(e.added_cosine, 0.98) << "layer " << e.layer;
    EXPECT_LE(e.added_relative_rms, e.through_relative_rms + 0.05) << "layer " << e.layer;
    if (e.kind == LayerKind::kMaxPool) {
      EXPECT_LT(e.added_relative_rms, 0.02);  // exact up to the input's rounding
    }
  }
  // The last layer's "through" error is the output's.
  EXPECT_NEAR(r->layers.back().through_cosine, (r->output_cosines[0] + r->output_cosines[1]) / 2, 0.01);
}

}  // namespace
}  // namespace sparseface::nn
