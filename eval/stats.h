// Summary statistics of the evaluations and benchmarks, defined once so that
// every table computes its median and tail the same way.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numeric>
#include <vector>

namespace sparseface::eval {

// The q-quantile as the sample at floor(q n) of the sorted values (the
// median of an even count is the upper middle one); NaN when empty.
inline double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(
      std::min<double>(static_cast<double>(v.size() - 1), std::floor(q * static_cast<double>(v.size()))));
  return v[i];
}

// quantile(v, 0.5), but 0 when empty (the benchmarks' convention).
inline double median(std::vector<double> v) { return v.empty() ? 0.0 : quantile(std::move(v), 0.5); }

inline double mean(const std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

}  // namespace sparseface::eval
