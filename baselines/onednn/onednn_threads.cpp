#include "baselines/onednn/onednn_threads.h"

#include <omp.h>

#include <filesystem>
#include <system_error>

namespace sparseface {

void onednn_use_one_thread() { omp_set_num_threads(1); }

int onednn_max_threads() { return omp_get_max_threads(); }

std::size_t process_thread_count() {
  std::error_code ec;
  std::size_t n = 0;
  for (std::filesystem::directory_iterator it("/proc/self/task", ec), end; !ec && it != end; it.increment(ec)) ++n;
  return ec ? 0 : n;
}

}  // namespace sparseface
