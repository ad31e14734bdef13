// sparseface bench nn --layers: where the time of one network goes, layer by
// layer, on our int8 runtime and on a second executor (oneDNN's). Each layer
// (each of the other's primitives) is timed alone but in the order of a
// whole run, so the caches hold what they hold in one; the medians of the
// layers add up to about a whole run.
#pragma once

#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "nn/int8_network.h"
#include "nn/model.h"

namespace sparseface::eval {

// The other executor: per primitive (step), the model layers it carries
// out (none for the input and output reorders), and how to run one step
// alone, or the whole network (which loads the input).
struct StepExecutor {
  std::vector<std::vector<std::size_t>> step_layers;
  std::vector<std::string> step_names;  // primitive and implementation, for the table
  std::function<void(std::size_t)> run_step;
  std::function<void()> run;
};

struct LayerTime {
  std::string what;     // "12 conv2d 3x3/1 64->64 16x16", or "input+output"
  double mmac = 0;      // multiply-accumulates of the layer
  double ours_us = 0;   // median wall time of run_layer (input+output: of a whole run minus its layers)
  double other_us = 0;  // its steps' medians summed (0 for a layer fused into another's step)
  std::string other;    // the other's primitives for this layer, or "fused into layer j"
};

// `repeats` interleaved rounds: in each, every layer of ours, then every step of the other's.
std::vector<LayerTime> time_layers(const nn::Model& model, nn::Int8Network& ours, std::span<const float> input,
                                   const StepExecutor& other, int repeats);

std::string format_layer_times(const std::string& network, const std::vector<LayerTime>& rows);

// The same as JSON: {"network", "ours_isa", "other": "onednn", "layers": [{"layer", "mmac", "ours_us",
// "other_us", "other"}...], "total": {...}}; ours_us is null where the table shows "-".
nlohmann::json layer_times_json(const std::string& network, const std::string& ours_isa,
                                const std::vector<LayerTime>& rows);

}  // namespace sparseface::eval
