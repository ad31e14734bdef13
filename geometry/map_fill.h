// Fills the pixels of a sparse map between its measured samples: normalized
// convolution (Knutsson and Westin, 1993) with a Gaussian G. Per channel c and
// the indicator m of measured pixels, value_c = (G * (m c)) / (G * m): an
// unmeasured pixel gets the Gaussian-weighted average of the samples around
// it, a measured one keeps its own value. A pixel is filled only where G * m
// reaches min_support of a full lattice of samples at sample_spacing_mm, so
// stray points do not spread and holes of several samples stay open. G is
// separable and the input sparse: the passes touch only rows with samples,
// within the samples' bounding box grown by the kernel radius (3 sigma).
// Why this method (smooth, the same bits for the same frame, linear in the
// samples; a filled (x, y) is its samples' centroid, not the pixel centre),
// how the defaults were chosen, and the figures: bench/README.md, "Map fill".
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace sparseface {

struct FillOptions {
  bool fill = true;                 // false: only the measured pixels are valid
  float sigma_mm = 3.0f;            // Gaussian sigma, about 0.8 of the sample spacing (bench/README.md, "Map fill")
  float sample_spacing_mm = 3.75f;  // the sensor's sample spacing on the face
  // Fraction of a full neighbourhood's weight a pixel needs to be filled.
  float min_support = 0.3f;
};

// Working buffers of the fill. Keep one next to a reused map so that the fill
// allocates nothing after the first frame.
struct FillScratch {
  std::vector<float> weight;                 // G * m, the support (valid inside the samples' region)
  std::vector<float> rows;                   // the horizontal pass of the plane being blurred
  std::vector<float> line;                   // one row of the vertical pass
  std::vector<float> kernel;                 // the 1-D Gaussian taps
  std::vector<std::uint8_t> row_has_sample;  // rows the passes can skip are 0
};

// Fills `channels` (planar, row-major, width * height each, holding the
// measured values where measured = 1) in place and writes `mask` (1 where
// measured or filled). Unmeasured pixels left unfilled are set to 0 in every
// channel. Every span must hold width * height elements.
void fill_unmeasured(int width, int height, float pixel_mm, const FillOptions& options,
                     std::span<const std::uint8_t> measured, std::span<const std::span<float>> channels,
                     std::span<std::uint8_t> mask, FillScratch& scratch);

}  // namespace sparseface
