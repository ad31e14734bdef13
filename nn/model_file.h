// Model files (nn/FORMAT.md): the graph, fp32 weights and the optional int8
// section, each in its own checksummed section. A reader checks every byte
// before it decodes it and validates the graph (validate_model) before it
// returns a Model, so a cut, damaged or inconsistent file is an error value.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "common/result.h"
#include "nn/model.h"

namespace sparseface::nn {

// The newest version this build reads and writes. Version 2 adds each
// tensor's largest code to the int8 section (7-bit activations); a model
// whose tensors all keep 255 is written as version 1, byte for byte as
// before, so that older readers still take every file they can run.
inline constexpr std::uint32_t kModelFormatVersion = 2;
// The version a model is written as: 2 if a tensor's largest code is below 255, else 1.
std::uint32_t format_version_for(const Model& model);

// The whole file's bytes (deterministic: the same model gives the same bytes).
Result<std::vector<std::uint8_t>> encode_model(const Model& model);
// `name` is put in error messages (the file's path).
Result<Model> decode_model(std::span<const std::uint8_t> bytes, const std::string& name);

// Writes `<path>.partial` and renames it, so a reader never sees half a file.
Status write_model(const std::filesystem::path& path, const Model& model);
Result<Model> read_model(const std::filesystem::path& path);

}  // namespace sparseface::nn
