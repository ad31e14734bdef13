// Counts every heap allocation of the test binary that includes this header,
// for the tests that check that a run allocates nothing after start-up. It
// replaces the global operator new and delete: plain, array, nothrow and
// sized forms, malloc and free underneath, so that whatever allocates (a
// nothrow buffer of std::stable_sort, say) is freed by the matching form and
// AddressSanitizer sees no alloc-dealloc mismatch.
//
// Include it in exactly one source file of a test binary: replacement
// functions cannot be inline, so a second copy is a duplicate-symbol link
// error, never a silent second counter.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

// GCC sees free() of what operator new returned and warns; here operator new
// is malloc, so the pair matches.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace sparseface::testing {

inline std::atomic<std::size_t> g_heap_allocations{0};

// Allocations since the binary started: read it before and after the code
// under test.
inline std::size_t heap_allocations() { return g_heap_allocations.load(std::memory_order_relaxed); }

inline void* counted_malloc(std::size_t size) {
  g_heap_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}

}  // namespace sparseface::testing

void* operator new(std::size_t size) {
  if (void* p = sparseface::testing::counted_malloc(size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  if (void* p = sparseface::testing::counted_malloc(size)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return sparseface::testing::counted_malloc(size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return sparseface::testing::counted_malloc(size);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
