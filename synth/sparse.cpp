#include "synth/sparse.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

namespace sparseface {
namespace {

std::int64_t floor_div(std::int64_t a, std::int64_t b) {
  const std::int64_t q = a / b;
  return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}

}  // namespace

CellFraction cell_fraction(double cell_size, double focal_px) {
  // Pixels per cell to 1e-6 of a pixel, reduced.
  constexpr std::int64_t kScale = 1000000;
  std::int64_t num = std::llround(cell_size * focal_px * kScale);
  std::int64_t den = kScale;
  const std::int64_t g = std::gcd(num, den);
  return {num / g, den / g};
}

Status sample_sparse_frame(const DenseScan& dense, const PinholeCamera& camera, const SparseSamplingOptions& options,
                           ProtocolRng& rng, SparseFrame& out) {
  const std::size_t n = dense.size();
  out.count = 0;

  // Noise: q points chosen by a partial Fisher-Yates shuffle, then q normals.
  const std::size_t q = (n * options.noisy_percent + 50) / 100;
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  for (std::size_t i = 0; i < q; ++i) std::swap(order[i], order[i + rng.index(n - i)]);
  std::vector<float> offset(n, 0.0f);  // along the ray, mm, positive away from the sensor
  std::vector<std::uint8_t> noisy(n, 0);
  for (std::size_t i = 0; i < q; ++i) {
    offset[order[i]] = static_cast<float>(options.noise_sigma_mm * rng.normal());
    noisy[order[i]] = 1;
  }

  // Cells: (row, column) in integers; points stay in pixel order within a cell.
  const CellFraction cell = cell_fraction(options.cell_size, camera.focal_px);
  if (cell.num <= 0) return Error{ErrorCode::kInvalidArgument, "cell size must be positive"};
  struct Keyed {
    std::int64_t row, col;
    std::uint32_t index;
  };
  std::vector<Keyed> keyed(n);
  for (std::size_t p = 0; p < n; ++p) {
    keyed[p] = {floor_div(std::int64_t{dense.pixel_j[p]} * cell.den, cell.num),
                floor_div(std::int64_t{dense.pixel_i[p]} * cell.den, cell.num), static_cast<std::uint32_t>(p)};
  }
  std::stable_sort(keyed.begin(), keyed.end(),
                   [](const Keyed& a, const Keyed& b) { return a.row != b.row ? a.row < b.row : a.col < b.col; });

  for (std::size_t begin = 0; begin < n;) {
    std::size_t end = begin + 1;
    while (end < n && keyed[end].row == keyed[begin].row && keyed[end].col == keyed[begin].col) ++end;
    const std::size_t chosen = keyed[begin + rng.index(end - begin)].index;
    begin = end;
    if (out.count == kSparseFrameCapacity) {
      return Error{ErrorCode::kOutOfRange, "more than " + std::to_string(kSparseFrameCapacity) +
                                               " sparse points: the face is too close to the sensor"};
    }
    const Eigen::Vector3f p = dense.points[chosen];
    const Eigen::Vector3f moved = p + offset[chosen] * p.normalized();
    const std::uint32_t k = out.count++;
    out.xyz[k][0] = moved.x();
    out.xyz[k][1] = moved.y();
    out.xyz[k][2] = moved.z();
    out.point_flags[k] = static_cast<std::uint8_t>((noisy[chosen] ? kPointNoisy : 0) |
                                                   (dense.surface[chosen] == Surface::kOccluder ? kPointOccluder : 0));
    out.confidence[k] = 255;
  }
  seal(out);
  return ok_status();
}

}  // namespace sparseface
