#include "eval/missed_dots.h"

#include <cmath>

namespace sparseface::eval {
namespace {

constexpr float kMatchPx = 1.0f;

// Points binned by pixel row, so that a dot looks only at the rows within 1 px.
class RowIndex {
 public:
  RowIndex(std::uint32_t height) : rows_(height + 2) {}
  void add(float u, float v, std::uint32_t index) {
    const long r = std::lround(v) + 1;
    if (r < 0 || r >= static_cast<long>(rows_.size())) return;
    rows_[static_cast<std::size_t>(r)].push_back({u, v, index});
  }
  // The index of an entry within kMatchPx of (u, v), or -1.
  long find(float u, float v) const {
    const long r0 = std::lround(v) + 1;
    for (long r = r0 - 1; r <= r0 + 1; ++r) {
      if (r < 0 || r >= static_cast<long>(rows_.size())) continue;
      for (const Entry& e : rows_[static_cast<std::size_t>(r)]) {
        if (std::hypot(e.u - u, e.v - v) < kMatchPx) return static_cast<long>(e.index);
      }
    }
    return -1;
  }

 private:
  struct Entry {
    float u, v;
    std::uint32_t index;
  };
  std::vector<std::vector<Entry>> rows_;
};

}  // namespace

void count_missed_dots(const SimTruth& truth, const SparseFrame& decoded, std::span<const DetectedDot> detections,
                       std::span<const DotOutcome> outcomes, const CameraIntrinsics& camera, MissedDots& missed) {
  RowIndex points(camera.height), dots(camera.height);
  for (std::uint32_t k = 0; k < decoded.count; ++k) {
    const float z = decoded.xyz[k][2];
    if (!(z > 0.0f)) continue;
    const auto f = static_cast<float>(camera.focal_px);
    points.add(f * decoded.xyz[k][0] / z + static_cast<float>(camera.cx),
               f * decoded.xyz[k][1] / z + static_cast<float>(camera.cy), k);
  }
  for (std::size_t i = 0; i < detections.size(); ++i)
    dots.add(detections[i].u, detections[i].v, static_cast<std::uint32_t>(i));

  for (const DotTruth& d : truth.dots) {
    if (!d.visible || points.find(d.pixel.x(), d.pixel.y()) >= 0) continue;
    const long i = dots.find(d.pixel.x(), d.pixel.y());
    if (i < 0 || static_cast<std::size_t>(i) >= outcomes.size()) {
      ++(static_cast<double>(d.signal_electrons) < MissedDots::kDimElectrons ? missed.undetected_dim
                                                                             : missed.undetected_bright);
      continue;
    }
    switch (outcomes[static_cast<std::size_t>(i)]) {
      case DotOutcome::kAmbiguous: ++missed.ambiguous; break;
      case DotOutcome::kOutOfRange: ++missed.out_of_range; break;
      case DotOutcome::kUncertain: ++missed.uncertain; break;
      case DotOutcome::kInconsistent:
      case DotOutcome::kDecoded:  // decoded, but its point is > 1 px from the dot: rejected as far as the dot goes
        ++missed.inconsistent;
        break;
    }
  }
}

}  // namespace sparseface::eval
