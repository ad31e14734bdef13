// Items 0..n-1 spread over `workers` threads, each thread with its own id
// (so that it can use its own copies of what is not thread-safe: a
// network, an input builder). The first error stops the rest and is
// returned; progress is reported from thread 0.
#pragma once

#include <atomic>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/result.h"
#include "eval/progress.h"

namespace sparseface::eval {

// work(worker, item) -> Status.
template <typename Work>
Status for_each_item(std::size_t n, unsigned workers, Progress& progress, Work work) {
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex mutex;
  std::optional<Error> error;
  const auto run = [&](unsigned id) {
    for (std::size_t i = next++; i < n; i = next++) {
      if (Status s = work(id, i); !s) {
        std::lock_guard lock(mutex);
        if (!error) error = Error{s.error().code, "item " + std::to_string(i) + ": " + s.error().message};
        next = n;
        return;
      }
      const std::size_t d = ++done;
      if (id == 0) progress.update(d);
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < workers; ++t) pool.emplace_back(run, t);
  run(0);
  for (std::thread& t : pool) t.join();
  progress.finish();
  if (error) return *error;
  return ok_status();
}

}  // namespace sparseface::eval
