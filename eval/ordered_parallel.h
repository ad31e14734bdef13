// Makes records on several threads and hands them to a sink in index order,
// so that output files are byte-identical whatever the thread count.
#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <optional>
#include <thread>
#include <vector>

#include "common/result.h"

namespace sparseface::eval {

template <typename T, typename Make, typename Sink, typename OnProgress>
Status generate_ordered(std::uint64_t count, unsigned threads, Make make, Sink sink, OnProgress on_progress) {
  threads = std::max(1u, threads);
  const std::uint64_t batch = 16ull * threads;
  std::vector<std::optional<Result<T>>> slots(batch);
  for (std::uint64_t begin = 0; begin < count; begin += batch) {
    const std::uint64_t n = std::min(batch, count - begin);
    const auto work = [&](unsigned worker) {
      for (std::uint64_t i = worker; i < n; i += threads) slots[i].emplace(make(begin + i));
    };
    std::vector<std::thread> pool;
    for (unsigned w = 1; w < threads; ++w) pool.emplace_back(work, w);
    work(0);
    for (std::thread& t : pool) t.join();
    for (std::uint64_t i = 0; i < n; ++i) {
      Result<T>& r = *slots[i];
      if (!r) return r.error();
      if (Status s = sink(r.value()); !s) return s;
      slots[i].reset();
    }
    on_progress(begin + n);
  }
  return ok_status();
}

}  // namespace sparseface::eval
