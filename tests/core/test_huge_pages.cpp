// The sweep tables' allocator: 2 MiB-aligned blocks in quarter-octave size classes, a freed block handed
// back to the next request of its class, and plain aligned memory below 2 MiB.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>

#include "sphx/huge_pages.hpp"

namespace sphx {
namespace {

constexpr std::size_t kMiB = std::size_t{1} << 20U;

bool alignedTo(const void* p, std::size_t a) { return reinterpret_cast<std::uintptr_t>(p) % a == 0; }

TEST(HugePages, FreedBlocksServeTheNextRequestOfTheirClassOnly) {
  void* a = detail::hugeAllocate(10 * kMiB);
  ASSERT_TRUE(alignedTo(a, 2 * kMiB));
  std::memset(a, 1, 10 * kMiB);  // the whole block is writable
  detail::hugeFree(a, 10 * kMiB);
  // 9 MiB rounds to the same 10 MiB class: the freed block comes back.
  void* b = detail::hugeAllocate(9 * kMiB);
  EXPECT_EQ(b, a);
  // While it is in use, a second request of the class gets another block.
  void* c = detail::hugeAllocate(9 * kMiB);
  EXPECT_NE(c, b);
  detail::hugeFree(c, 9 * kMiB);
  detail::hugeFree(b, 9 * kMiB);
  // A larger class does not take a block too small for it.
  void* d = detail::hugeAllocate(11 * kMiB);
  EXPECT_NE(d, a);
  EXPECT_NE(d, c);
  ASSERT_TRUE(alignedTo(d, 2 * kMiB));
  std::memset(d, 2, 11 * kMiB);
  detail::hugeFree(d, 11 * kMiB);
}

TEST(HugePages, SmallBlocksAreCacheLineAligned) {
  void* p = detail::hugeAllocate(1000);
  EXPECT_TRUE(alignedTo(p, 64));
  detail::hugeFree(p, 1000);
  HugeVector<double> v(100, 3.0);  // the vector form: filled by assign, as the tables are
  EXPECT_TRUE(alignedTo(v.data(), 64));
  EXPECT_EQ(v[99], 3.0);
}

}  // namespace
}  // namespace sphx
