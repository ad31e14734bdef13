// One thread for oneDNN: Debian builds it on OpenMP (libgomp), whose team
// size is a per-thread setting read when oneDNN plans a primitive and when
// it opens a parallel region. OMP_NUM_THREADS would have to be in the
// environment before libgomp loads; omp_set_num_threads works at any time,
// for the thread that calls it.
#pragma once

#include <cstddef>

namespace sparseface {

// The calling thread's OpenMP regions (and so oneDNN's) run one thread.
void onednn_use_one_thread();

// Threads an OpenMP region opened on this thread would get now.
int onednn_max_threads();

// Threads of this process now (entries of /proc/self/task; 0 if unreadable):
// equal before and after oneDNN ran means it started no thread pool.
std::size_t process_thread_count();

}  // namespace sparseface
