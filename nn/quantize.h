// Post-training quantisation: an fp32 model and calibration inputs in, the
// int8 section (QIN8, nn/FORMAT.md) out, with a report of the error each
// layer adds.
//
// Activations: every tensor's range [lo, hi] over the calibration inputs,
// widened to hold 0 (so padding and ReLU's floor are exact), gives
// scale = (hi - lo) / 255 and zero_point = round(-lo / scale). lo and hi are
// the minimum and maximum, or (kPercentile) the given percentile of a
// 4096-bin histogram of each end. Max pooling and flatten keep their
// input's parameters (required by the int8 kernels). Weights: per output
// channel, scale = max |w| / 127 (8 bits, levels [-127, 127]) or, with
// weight_bits = 7, max |w| / 63 (levels [-63, 63]): half the resolution,
// for the AVX2-only kernels, which run layers whose weights all lie in
// [-64, 64] on vpmaddubsw exactly and faster (nn/kernels/README.md;
// figures: bench/README.md). The error report shows what that costs.
#pragma once

#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "common/result.h"
#include "nn/kernels/isa.h"
#include "nn/model.h"

namespace sparseface::nn {

enum class RangeMethod { kMinMax, kPercentile };

struct CalibrationOptions {
  RangeMethod method = RangeMethod::kMinMax;
  // kPercentile: hi is this percentile of the values, lo the (100 - p)th.
  double percentile = 99.99;
  // 8: weights in [-127, 127]; 7: in [-63, 63]. Nothing else.
  int weight_bits = 8;
  // 8: every tensor's codes in [0, 255]; 7: the tensors convolutions read in
  // [0, 127] over the same calibrated range (activation_params() in
  // int8_network.h: the runtime's rule, so the file runs as an 8-bit one does
  // with NetworkOptions::activation_bits = 7). Nothing else.
  int activation_bits = 8;
};

// The largest int8 weight level for `weight_bits` (127 or 63).
constexpr int weight_levels(int weight_bits) { return (1 << (weight_bits - 1)) - 1; }

// Every layer's weight scales (QuantParams::weight_scales) for weight_bits 8
// or 7: per output channel of a convolution or fully connected layer
// max |w| / weight_levels(bits) (1 for an all-zero channel), empty for the
// other layers. What calibrate() stores, and what Int8Network uses to
// re-derive a model's weights at another width (NetworkOptions::weight_bits).
Result<std::vector<std::vector<float>>> weight_scales(const Model& model, int weight_bits);

// inputs: N planar C x H x W inputs back to back (N >= 1).
Result<QuantParams> calibrate(const Model& model, std::span<const float> inputs, const CalibrationOptions& options);

// Per layer, the int8 network against fp32 on the given inputs:
// "added" runs the layer alone in int8 on its fp32 inputs (quantised), so it
// is the error this layer adds; "through" is the whole int8 network up to
// this layer. Relative RMS = ||int8 - fp32|| / ||fp32||; cosine of the two.
// weight_max: the largest |int8 weight| of the layer (0 without weights),
// at most 63 with 7-bit weights; quant: its output's activation parameters
// (max_code 127 for a tensor at 7 bits).
struct LayerError {
  std::size_t layer = 0;
  LayerKind kind = LayerKind::kConv2d;
  std::uint32_t output = 0;
  int weight_max = 0;
  TensorQuant quant;
  double added_relative_rms = 0.0, added_cosine = 1.0;
  double through_relative_rms = 0.0, through_cosine = 1.0;
};

struct QuantizationReport {
  std::vector<LayerError> layers;
  std::vector<double> output_cosines;  // per input, output 0 of int8 vs fp32
};

// The model runs with its own int8 section (7-bit tensors where it holds them).
Result<QuantizationReport> measure_quantization_error(const Model& quantized, std::span<const float> inputs, Isa isa);

// A calibration file: raw little-endian float32, N x C x H x W for the
// model's input shape (N from the file's size).
Result<std::vector<float>> read_calibration_file(const std::filesystem::path& path, const TensorShape& input);

}  // namespace sparseface::nn
