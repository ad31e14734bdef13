#include "pipeline/fusion.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace sparseface {
namespace {

// Grid side limit: a 200 mm face at 3 mm is 67 cells; a wider cloud gets
// wider cells (still >= the radius), so the grid never needs to grow.
constexpr int kMaxCellsPerSide = 128;

}  // namespace

Fuser::Fuser(std::size_t max_frames, FusionOptions options)
    : options_(options), max_points_(max_frames * kSparseFrameCapacity) {
  cell_start_.resize(static_cast<std::size_t>(kMaxCellsPerSide) * kMaxCellsPerSide + 1);
  sorted_.resize(max_points_);
  cell_of_.resize(max_points_);
  z_mean_.resize(max_points_);
  has_mean_.resize(max_points_);
}

Status Fuser::fuse(std::span<const SparseFrame* const> frames, std::span<const RigidTransform> to_reference,
                   FusedCloud& out) {
  out.points.clear();
  out.frame.clear();
  out.flags.clear();
  out.denoised = 0;
  if (frames.size() != to_reference.size())
    return Error{ErrorCode::kInvalidArgument, "fuse: " + std::to_string(frames.size()) + " frames but " +
                                                  std::to_string(to_reference.size()) + " transforms"};
  if (frames.size() * kSparseFrameCapacity > max_points_)
    return Error{ErrorCode::kInvalidArgument,
                 "fuse: " + std::to_string(frames.size()) + " frames exceed the fuser's capacity"};
  out.points.reserve(max_points_);
  out.frame.reserve(max_points_);
  out.flags.reserve(max_points_);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const SparseFrame& f = *frames[k];
    if (f.count > kSparseFrameCapacity) {
      out.points.clear();
      out.frame.clear();
      out.flags.clear();
      return Error{ErrorCode::kInvalidArgument, "fuse: frame " + std::to_string(k) + " has a bad count"};
    }
    const Eigen::Matrix3f r = to_reference[k].rotation.matrix().cast<float>();
    const Eigen::Vector3f t = to_reference[k].translation.cast<float>();
    for (std::uint32_t i = 0; i < f.count; ++i) {
      out.points.push_back(r * Eigen::Vector3f(f.xyz[i][0], f.xyz[i][1], f.xyz[i][2]) + t);
      out.frame.push_back(static_cast<std::uint8_t>(k));
      out.flags.push_back(f.point_flags[i]);
    }
  }
  if (options_.denoise) denoise(out);
  return ok_status();
}

void Fuser::denoise(FusedCloud& cloud) {
  const std::size_t n = std::min(cloud.points.size(), max_points_);
  if (n == 0) return;
  float min_x = cloud.points[0].x(), max_x = min_x, min_y = cloud.points[0].y(), max_y = min_y;
  for (std::size_t i = 1; i < n; ++i) {
    min_x = std::min(min_x, cloud.points[i].x());
    max_x = std::max(max_x, cloud.points[i].x());
    min_y = std::min(min_y, cloud.points[i].y());
    max_y = std::max(max_y, cloud.points[i].y());
  }
  const float radius = options_.neighbour_radius_mm;
  const float span = std::max(max_x - min_x, max_y - min_y);
  const float cell = std::max(radius, span / static_cast<float>(kMaxCellsPerSide - 1));
  const int nx = std::min(kMaxCellsPerSide, static_cast<int>((max_x - min_x) / cell) + 1);
  const int ny = std::min(kMaxCellsPerSide, static_cast<int>((max_y - min_y) / cell) + 1);
  const auto cell_index = [&](int cx, int cy) { return static_cast<std::size_t>(cy) * nx + cx; };
  const auto coord = [&](float v, float lo, int cells) {
    return std::clamp(static_cast<int>((v - lo) / cell), 0, cells - 1);
  };

  // Counting sort of the points by cell.
  const std::size_t cells = static_cast<std::size_t>(nx) * ny;
  std::fill(cell_start_.begin(), cell_start_.begin() + static_cast<std::ptrdiff_t>(cells) + 1, 0u);
  for (std::size_t i = 0; i < n; ++i) {
    cell_of_[i] = static_cast<std::uint32_t>(
        cell_index(coord(cloud.points[i].x(), min_x, nx), coord(cloud.points[i].y(), min_y, ny)));
    ++cell_start_[cell_of_[i] + 1];
  }
  for (std::size_t c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
  // Place each point at its cell's cursor (cell_start_[c] advances), then
  // shift the starts back: cell c's points are sorted_[start[c] .. start[c+1]).
  for (std::size_t i = 0; i < n; ++i) sorted_[cell_start_[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
  for (std::size_t c = cells; c > 0; --c) cell_start_[c] = cell_start_[c - 1];
  cell_start_[0] = 0;

  const float r2 = radius * radius;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = cloud.points[i];
    const int cx = coord(p.x(), min_x, nx), cy = coord(p.y(), min_y, ny);
    double sum = 0.0;
    std::uint32_t count = 0;
    for (int y = std::max(cy - 1, 0); y <= std::min(cy + 1, ny - 1); ++y) {
      for (int x = std::max(cx - 1, 0); x <= std::min(cx + 1, nx - 1); ++x) {
        const std::size_t c = cell_index(x, y);
        for (std::uint32_t s = cell_start_[c]; s < cell_start_[c + 1]; ++s) {
          const std::uint32_t j = sorted_[s];
          if (j == i) continue;
          const float dx = cloud.points[j].x() - p.x(), dy = cloud.points[j].y() - p.y();
          if (dx * dx + dy * dy <= r2) {
            sum += static_cast<double>(cloud.points[j].z());
            ++count;
          }
        }
      }
    }
    has_mean_[i] = count > 0;
    z_mean_[i] = count > 0 ? static_cast<float>(sum / count) : p.z();
  }
  std::uint32_t changed = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (has_mean_[i] && std::abs(cloud.points[i].z() - z_mean_[i]) > options_.z_tolerance_mm) {
      cloud.points[i].z() = z_mean_[i];
      ++changed;
    }
  }
  cloud.denoised = changed;
}

}  // namespace sparseface
