#pragma once
// An allocator for the sweep's large tables (tens of MB each, read at random rows). Blocks of 2 MiB
// and more ask the kernel for 2 MiB pages (madvise MADV_HUGEPAGE, honoured where transparent huge
// pages are "madvise" or "always"), so that random rows do not each miss the TLB, and freed blocks are
// kept for the next table of about their size (up to 256 MB in all): a new sample, γ or study then
// writes into memory it already owns instead of waiting for the kernel to clear fresh pages (15-25 ms
// for the three tables of a sweep at N = 10⁴).
#include <cstddef>
#include <new>
#include <utility>
#include <vector>

namespace sphx {

namespace detail {
void* hugeAllocate(std::size_t bytes);             // throws std::bad_alloc
void hugeFree(void* p, std::size_t bytes) noexcept;
}  // namespace detail

template <class T>
struct HugePageAllocator {
  using value_type = T;
  HugePageAllocator() noexcept = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) noexcept {}  // NOLINT(google-explicit-constructor)

  T* allocate(std::size_t n) { return static_cast<T*>(detail::hugeAllocate(n * sizeof(T))); }
  void deallocate(T* p, std::size_t n) noexcept { detail::hugeFree(p, n * sizeof(T)); }
  // resize() leaves new values uninitialised (the tables write every entry); assign(n, v) still fills.
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  friend bool operator==(const HugePageAllocator&, const HugePageAllocator&) noexcept { return true; }
};

template <class T>
using HugeVector = std::vector<T, HugePageAllocator<T>>;

}  // namespace sphx
