// Point clouds as binary little-endian PLY (float x y z, optionally uchar
// red green blue per vertex), the layout MeshLab, Open3D and CloudCompare
// open directly: for looking at frames and fused clouds.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "common/result.h"
#include "frames/sparse_frame.h"

namespace sparseface {

using Rgb8 = std::array<std::uint8_t, 3>;

// Writes `points`, with one colour per point when `colors` is not empty
// (then it must be as long as `points`: kInvalidArgument otherwise).
Status write_ply(const std::filesystem::path& path, std::span<const Eigen::Vector3f> points,
                 std::span<const Rgb8> colors = {});

// Writes the frame's `count` points coloured by their flags (point_flag_color).
Status write_ply(const std::filesystem::path& path, const SparseFrame& frame);

// The colour a frame's point gets in a PLY: occluder blue, else noisy red,
// else grey. An occluder point that is also noisy shows as occluder, the
// stronger statement about it (it is not on the face at all).
Rgb8 point_flag_color(std::uint8_t point_flags);

// Reads the vertex positions of a binary little-endian PLY whose first
// element is "vertex" with scalar properties including float (or double)
// x, y, z; other properties and later elements are skipped. Meant for round
// trips of what write_ply writes, not as a general PLY reader.
Result<std::vector<Eigen::Vector3f>> read_ply_points(const std::filesystem::path& path);

}  // namespace sparseface
