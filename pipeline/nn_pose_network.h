// The nn/ executors behind registration's PoseNetwork: fp32 (the accuracy
// reference) and int8 (what the device runs). Opening checks the file
// (format, version, checksums, shapes) and plans the network once.
#pragma once

#include <filesystem>
#include <memory>

#include "common/result.h"
#include "pipeline/pose_network.h"

namespace sparseface {

// kInt8SevenBit: the int8 section's activation parameters with the weights
// re-derived from the fp32 ones in [-63, 63] (nn::NetworkOptions::
// weight_bits), which CPUs without AVX-VNNI run about 1.4x faster.
// kInt8SevenBitActivations: that, and 7-bit activations on the tensors
// convolutions read (nn::NetworkOptions::activation_bits), a further 1.2x
// there.
enum class NetworkPrecision { kFp32, kInt8, kInt8SevenBit, kInt8SevenBitActivations };

// The int8 precisions need a model with an int8 section (`sparseface nn
// quantize`); their instruction set comes from SPARSEFACE_NN_ISA or the
// CPU's best.
Result<std::unique_ptr<PoseNetwork>> open_pose_network(const std::filesystem::path& model,
                                                       NetworkPrecision precision);

}  // namespace sparseface
