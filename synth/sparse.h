// The paper's sparse frame (PROTOCOLS.md, "Scans and sparse frames"): a
// tenth of the dense points get Gaussian noise along their viewing ray,
// then one dense point per square image cell is kept, as a dot projector
// of fixed angular density would sample the face.
#pragma once

#include <cstdint>

#include "common/result.h"
#include "frames/sparse_frame.h"
#include "common/random.h"
#include "synth/render.h"

namespace sparseface {

struct SparseSamplingOptions {
  double noise_sigma_mm = 2.0;       // the paper's N(0, 4)
  std::uint32_t noisy_percent = 10;  // q = floor((n * pct + 50) / 100): floor((n + 5) / 10) at 10%
  double cell_size = 0.0125;         // side of a cell in normalised image units (3.75 mm at 300 mm)
};

// Cell side in pixels as an exact fraction num/den, so that cell indices are
// computed in integers (floor(4 i / 25) for the defaults).
struct CellFraction {
  std::int64_t num = 25;
  std::int64_t den = 4;
};
CellFraction cell_fraction(double cell_size, double focal_px);

// Draws with `rng` (the generator of purpose 16 + k of frame k) in the
// protocol's order: noisy choice, noise, one uniform per non-empty cell.
// Fails if more points survive than a SparseFrame holds.
Status sample_sparse_frame(const DenseScan& dense, const PinholeCamera& camera, const SparseSamplingOptions& options,
                           ProtocolRng& rng, SparseFrame& out);

}  // namespace sparseface
