// The nn/ executors behind registration's InferenceNetwork: fp32 (the accuracy
// reference) and int8 (what the device runs). Opening checks the file
// (format, version, checksums, shapes) and plans the network once.
#pragma once

#include <filesystem>
#include <memory>

#include "common/result.h"
#include "pipeline/inference_network.h"

namespace sparseface {

// kInt8SevenBit: the int8 section's activation parameters with the weights
// re-derived from the fp32 ones in [-63, 63] (nn::NetworkOptions::
// weight_bits), which CPUs without AVX-VNNI run faster.
// kInt8SevenBitActivations: that, and 7-bit activations on the tensors
// convolutions read (nn::NetworkOptions::activation_bits), faster still
// there. Figures: bench/README.md ("After the driver work", "7-bit
// activations") and models/drnet/README.md ("7-bit weights on CPUs without
// VNNI").
enum class NetworkPrecision { kFp32, kInt8, kInt8SevenBit, kInt8SevenBitActivations };

// The int8 precisions need a model with an int8 section (`sparseface nn
// quantize`); their instruction set comes from SPARSEFACE_NN_ISA or the
// CPU's best.
Result<std::unique_ptr<InferenceNetwork>> open_inference_network(const std::filesystem::path& model,
                                                                 NetworkPrecision precision);

}  // namespace sparseface
