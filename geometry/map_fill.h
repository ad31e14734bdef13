// Fills the pixels of a sparse map between its measured samples.
//
// Method: normalized convolution (Knutsson and Westin, 1993) with a Gaussian.
// For every channel c (x, y, z of a coordinate map; depth of a depth map) and
// the indicator m of measured pixels,
//
//     weight = G * m,      value_c = (G * (m c)) / weight,
//
// i.e. each unmeasured pixel gets the Gaussian-weighted average of the
// measured samples around it. Measured pixels keep their own exact value
// (they are never averaged). G is separable and its input sparse, so the
// horizontal pass scatters each sample's 2 ceil(3 sigma) + 1 taps into its
// row and the vertical pass adds only rows that hold samples; the work is
// linear in the face's area and nothing outside the samples' bounding box
// grown by the kernel radius is touched.
//
// Validity: a pixel counts as filled only where `weight` reaches min_support
// times the weight a full neighbourhood would give, a complete lattice of
// samples at sample_spacing_mm, which is (pixel_mm / sample_spacing_mm)^2
// (the kernel sums to 1, so weight is a local number of samples per pixel).
// Past the last row of samples the weight falls off like a Gaussian edge, so
// the fill stops within about one spacing of the outermost samples
// and it can never reach past the kernel's
// radius (3 sigma, 2.4 spacings). A lone stray point carries 0.25 of a full
// neighbourhood at its own pixel, below the default 0.3, so it spreads into
// nothing. Inside the face one missing sample leaves about 0.70 of the full
// weight at its centre and is filled; a 2 x 2 block of them (0.30..0.36)
// sits at the threshold; a hole three samples across (0.10 at the centre of
// a 3 x 3 block) keeps an unfilled core instead of being bridged with
// invented surface. (A 0.75 mm jitter of the samples spreads the support
// inside the face to 0.75..1.25; see the tests for these margins.)
//
// Why this method. The samples lie about one per 3.75 mm cell. A Gaussian
// with sigma 0.8 of that spacing (3 mm, 3.84 px at 0.78 mm per pixel)
// averages about 8 samples (4 pi sigma^2 / spacing^2) at every pixel, so the
// fill is smooth (on an exact lattice the weight would be flat but for the
// rounding of the samples to pixels); it is a fixed sequence of float
// operations, so the same frame gives the same map bit for bit; and it is
// linear in time (a 256 x 256 depth map of a 950-point frame takes 0.6 ms, a
// coordinate map 1.2 ms, on one core at -O2). The defaults were chosen on
// real protocol frames, not on a lattice: those keep one point at random per
// cell, so neighbours lie 0 to 7.5 mm apart. Over 20 of them (frame 0 of the
// protocol sequences of identities 100000..100019), against the face's exact
// footprint (the dense scan's measured pixels), sigma 3 mm with min_support
// 0.3 covers 99.7% of the face and spills onto 8.2% of its area outside it, a
// ring about 1.7 mm wide: half the cell an outline sample stands for.
// The same test with other FillOptions: 2 mm / 0.3 96.6% covered, 6.9% spilled; 3 / 0.5 94.5%, 3.7%;
// 3 / 0.15 99.99%, 13%; 2.5 / 0.3 99.3%, 7.7%. The alternatives are worse
// for this data: a Delaunay triangulation
// with linear interpolation costs more (O(n log n) triangulation plus
// rasterising every triangle) and bridges holes and concave outlines with
// long thin triangles unless those are detected and cut, and
// nearest-neighbour fill leaves flat steps at the cell borders that a CNN
// sees as edges.
//
// Accuracy: every filled point is a convex combination of measured points,
// so on a plane the filled (x, y, z) lie on the plane exactly (up to float
// rounding), and on a curved surface the average lies inside the curve by
// about (spread of the averaged samples)^2 / (2 radius), 0.12 mm for an
// 80 mm sphere facing the camera and 0.23 mm where it slopes by 1.1. But a
// filled pixel's (x, y) is the weighted centroid of its samples, not the
// pixel centre: more than a kernel radius inside the face it is off by up to
// about 0.75 mm (sample jitter plus the pixel quantisation of the weights),
// one spacing inside the outline by up to 1.4 mm, and on the filled rim past
// the outline by up to 5.5 mm (all samples on one side). So a value read as
// "z at the pixel centre", as a depth map is, carries an error of slope times
// that offset: 0.3 mm on a plane sloping by 0.25, 1 mm where a sphere slopes
// by 1.1. A first-order (local plane) normalized convolution would remove it
// at about twice the cost.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace sparseface {

struct FillOptions {
  bool fill = true;                 // false: only the measured pixels are valid
  float sigma_mm = 3.0f;            // Gaussian sigma, about 0.8 of the sample spacing (see above)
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
