// The depth map FRNet reads: a face cloud moved into the canonical pose
// (face_alignment.h) and rendered orthographically onto a square grid
// centred on the canonical nose tip. One projection for every input the
// recognition settings use: a fused burst, a dense scan, a single sparse
// frame, or each frame of a burst as its own channel.
//
// Pixel values are heights towards the sensor, h = (range - depth) / range
// with depth = z - center.z in mm: the nose tip is about 1, a point `range`
// behind it 0, and a pixel with no data 0 (so "no data" reads as "far").
// Several points in a pixel are averaged (a fused burst puts a few in each;
// their mean is what fusion gains over one frame); holes between samples are
// filled by the maps' normalised convolution (geometry/map_fill.h).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "common/result.h"
#include "geometry/map_fill.h"
#include "geometry/map_geometry.h"
#include "geometry/rigid_transform.h"

namespace sparseface {

struct RecognitionMapOptions {
  int size = 64;             // pixels across (the paper's 256 x 256 is size 256)
  float extent_mm = 190.0f;  // across the map: the protocol's 95 mm crop radius, twice
  float depth_range_mm = 100.0f;
  // The canonical nose tip: the template is the mean face at the standard
  // pose, whose placement nose tip is (0, 0, 300).
  Eigen::Vector3f center{0.0f, 0.0f, 300.0f};
  FillOptions fill{};
};

class RecognitionMapper {
 public:
  // Errors: a size outside 8..1024, a non-positive extent or range.
  static Result<RecognitionMapper> create(RecognitionMapOptions options = {});

  std::size_t plane_size() const { return static_cast<std::size_t>(options_.size) * options_.size; }
  const RecognitionMapOptions& options() const { return options_; }
  MapGeometry geometry() const;

  // Renders `points` moved by `to_canonical` into `out` (plane_size()
  // floats). Returns the number of pixels that hold a measured point.
  // Allocates nothing: every buffer is sized at create().
  Result<std::size_t> render(std::span<const Eigen::Vector3f> points, const RigidTransform& to_canonical,
                             std::span<float> out);

 private:
  explicit RecognitionMapper(RecognitionMapOptions options);

  RecognitionMapOptions options_;
  std::vector<float> depth_sum_;
  std::vector<std::uint16_t> count_;
  std::vector<std::uint8_t> measured_;
  std::vector<std::uint8_t> mask_;
  FillScratch scratch_;
};

}  // namespace sparseface
