#include "sphx/huge_pages.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <cstdlib>
#include <iterator>
#include <mutex>

namespace sphx::detail {

namespace {

constexpr std::size_t kHuge = std::size_t{2} << 20U;
constexpr std::size_t kCacheLimit = std::size_t{256} << 20U;

struct Block {
  void* p;
  std::size_t bytes;  // as allocated: a multiple of kHuge
};

struct Cache {
  std::mutex lock;
  std::vector<Block> blocks;  // oldest first
  std::size_t bytes = 0;
};

// Never destroyed: a table in a static object may be freed after every other static is gone. What the
// cache holds at exit goes back with the process.
Cache& cache() {
  static Cache* c = new Cache;
  return *c;
}

// Blocks come in size classes a quarter octave apart (2 MiB multiples): a table that grows a little
// (a few % more particles) still fits the block of its predecessor, for at most 19 % of slack.
std::size_t rounded(std::size_t bytes) {
  std::size_t size = kHuge;
  while (size < bytes) {
    const auto next = static_cast<std::size_t>(static_cast<double>(size) * 1.1892);  // 2^(1/4)
    size = std::max(size + kHuge, (next + kHuge - 1) / kHuge * kHuge);
  }
  return size;
}

}  // namespace

void* hugeAllocate(std::size_t bytes) {
  if (bytes < kHuge) {
    void* p = std::aligned_alloc(64, (bytes + 63) / 64 * 64);
    if (p == nullptr) throw std::bad_alloc();
    return p;
  }
  const std::size_t want = rounded(bytes);
  {
    // A kept block of the request's class, the most recently freed first; its size is the class, so
    // freeing it again records it exactly.
    Cache& c = cache();
    const std::lock_guard<std::mutex> hold(c.lock);
    for (auto it = c.blocks.rbegin(); it != c.blocks.rend(); ++it)
      if (it->bytes == want) {
        void* p = it->p;
        c.bytes -= it->bytes;
        c.blocks.erase(std::next(it).base());
        return p;
      }
  }
  void* p = std::aligned_alloc(kHuge, want);
  if (p == nullptr) throw std::bad_alloc();
  (void)madvise(p, want, MADV_HUGEPAGE);  // advice only: without it the pages are ordinary ones
  return p;
}

void hugeFree(void* p, std::size_t bytes) noexcept {
  if (p == nullptr) return;
  if (bytes < kHuge) {
    std::free(p);
    return;
  }
  const std::size_t size = rounded(bytes);
  Cache& c = cache();
  std::vector<void*> release;
  {
    const std::lock_guard<std::mutex> hold(c.lock);
    c.blocks.push_back(Block{p, size});
    c.bytes += size;
    while (c.bytes > kCacheLimit && !c.blocks.empty()) {  // the oldest go back to the system
      release.push_back(c.blocks.front().p);
      c.bytes -= c.blocks.front().bytes;
      c.blocks.erase(c.blocks.begin());
    }
  }
  for (void* q : release) std::free(q);
}

}  // namespace sphx::detail
