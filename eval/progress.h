// Progress of a long job on stderr, for every tool that runs one.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace sparseface::eval {

// "label 1200/4000 (30%), 85/s, 23 s left" on stderr, at most twice a second.
class Progress {
 public:
  Progress(std::string label, std::uint64_t total, bool quiet);
  void update(std::uint64_t done);
  void finish();

 private:
  std::string label_;
  std::uint64_t total_;
  bool quiet_;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace sparseface::eval
