// How sparseface bench times things: medians of wall time and of the
// calling thread's CPU time. On a shared machine the CPU time leaves out the
// time other processes held the core (not the cache they took). Runs that
// are compared with each other go in interleaved rounds, one run of each per
// round, so that a change of load hits all of them alike.
#pragma once

#include <algorithm>
#include <chrono>
#include <ctime>
#include <functional>
#include <vector>

#include "eval/stats.h"

namespace sparseface::eval {

struct Timing {
  double ms = 0, cpu_ms = 0;
};

inline double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

// Each run 3 times to warm up, then `repeats` rounds of one run each, in
// order; the medians per run.
inline std::vector<Timing> interleaved_medians(const std::vector<std::function<void()>>& runs, int repeats) {
  for (const auto& run : runs)
    for (int i = 0; i < 3; ++i) run();
  std::vector<std::vector<double>> wall(runs.size()), cpu(runs.size());
  for (int r = 0; r < repeats; ++r) {
    for (std::size_t k = 0; k < runs.size(); ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = thread_cpu_ms();
      runs[k]();
      cpu[k].push_back(thread_cpu_ms() - c0);
      wall[k].push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
  }
  std::vector<Timing> t;
  for (std::size_t k = 0; k < runs.size(); ++k) t.push_back({median(wall[k]), median(cpu[k])});
  return t;
}

inline Timing median_ms(const std::function<void()>& run, int repeats) {
  return interleaved_medians({run}, repeats)[0];
}

}  // namespace sparseface::eval
