#pragma once
// Private to the core: a stable sort of (key, id) pairs by an unsigned 64-bit key.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "sphx/types.hpp"

namespace sphx::detail {

// Sorts (key, id) by key, equal keys keeping their order: a least-significant-digit radix sort over
// 11-bit digits, skipping digits all keys share. With ids in increasing order on entry, ties end by
// id. Several times faster than a comparison sort for large n.
inline void sortByKey(std::vector<std::uint64_t>& key, std::vector<ParticleId>& id) {
  constexpr unsigned kBits = 11;
  constexpr std::size_t kBuckets = std::size_t{1} << kBits;
  const std::size_t n = key.size();
  std::vector<std::uint64_t> key2(n);
  std::vector<ParticleId> id2(n);
  std::vector<std::size_t> start(kBuckets);
  for (unsigned shift = 0; shift < 64; shift += kBits) {
    std::fill(start.begin(), start.end(), 0);
    for (const std::uint64_t k : key) ++start[(k >> shift) & (kBuckets - 1)];
    if (n == 0 || start[(key[0] >> shift) & (kBuckets - 1)] == n) continue;  // one digit for all
    std::size_t sum = 0;
    for (std::size_t& c : start) sum += std::exchange(c, sum);
    for (std::size_t q = 0; q < n; ++q) {
      const std::size_t at = start[(key[q] >> shift) & (kBuckets - 1)]++;
      key2[at] = key[q];
      id2[at] = id[q];
    }
    key.swap(key2);
    id.swap(id2);
  }
}

}  // namespace sphx::detail
