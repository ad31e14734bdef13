// What the pipeline's stages need from an inference engine: planar
// C x H x W floats in, a few floats out (DRNet's pose, FRNet's embedding).
// The fp32 and int8 executors of nn/ both fit behind it
// (pipeline/nn_inference_network.h), and tests can put a network of their
// own behind it.
#pragma once

#include <span>

#include "common/result.h"

namespace sparseface {

class InferenceNetwork {
 public:
  virtual ~InferenceNetwork() = default;
  // Input: input_size() floats, planar. Output: valid until the next run.
  virtual Result<std::span<const float>> run(std::span<const float> input) = 0;
  virtual std::size_t input_size() const = 0;
  virtual std::size_t output_size() const = 0;
};

}  // namespace sparseface
