#include "eval/progress.h"

#include <cstdio>
#include <utility>

namespace sparseface::eval {

Progress::Progress(std::string label, std::uint64_t total, bool quiet)
    : label_(std::move(label)), total_(total), quiet_(quiet), start_(std::chrono::steady_clock::now()), last_(start_) {}

void Progress::update(std::uint64_t done) {
  if (quiet_) return;
  const auto now = std::chrono::steady_clock::now();
  if (done != total_ && now - last_ < std::chrono::milliseconds(500)) return;
  last_ = now;
  const double seconds = std::chrono::duration<double>(now - start_).count();
  const double rate = seconds > 0 ? static_cast<double>(done) / seconds : 0.0;
  const double left = rate > 0 ? static_cast<double>(total_ - done) / rate : 0.0;
  std::fprintf(stderr, "\r%s %llu/%llu (%.0f%%), %.1f/s, %.0f s left   ", label_.c_str(),
               static_cast<unsigned long long>(done), static_cast<unsigned long long>(total_),
               total_ ? 100.0 * static_cast<double>(done) / static_cast<double>(total_) : 100.0, rate, left);
}

void Progress::finish() {
  if (!quiet_) {
    update(total_);
    std::fprintf(stderr, "\n");
  }
}

}  // namespace sparseface::eval
