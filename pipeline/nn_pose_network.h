// The nn/ executors behind registration's PoseNetwork: fp32 (the accuracy
// reference) and int8 (what the device runs). Opening checks the file
// (format, version, checksums, shapes) and plans the network once.
#pragma once

#include <filesystem>
#include <memory>

#include "common/result.h"
#include "pipeline/pose_network.h"

namespace sparseface {

enum class NetworkPrecision { kFp32, kInt8 };

// kInt8 needs a model with an int8 section (`sparseface nn quantize`); its
// instruction set comes from SPARSEFACE_NN_ISA or the CPU's best.
Result<std::unique_ptr<PoseNetwork>> open_pose_network(const std::filesystem::path& model,
                                                       NetworkPrecision precision);

}  // namespace sparseface
