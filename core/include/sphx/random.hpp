#pragma once
// A portable random stream: SplitMix64 (Steele, Lea & Flood 2014; Vigna's reference code).
// Only integer arithmetic and one exact scaling, so the same seed gives the same bits on every
// compiler and standard library (std:: distributions do not promise that).
#include <cstdint>

namespace sphx {

class SplitMix64 {
 public:
  explicit constexpr SplitMix64(std::uint64_t seed) noexcept : m_state(seed) {}

  constexpr std::uint64_t next() noexcept {
    std::uint64_t z = (m_state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30U)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27U)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31U);
  }

  // Uniform on [0, 1): the top 53 bits scaled by 2^-53, which is exact.
  constexpr double uniform() noexcept { return static_cast<double>(next() >> 11U) * 0x1.0p-53; }

 private:
  std::uint64_t m_state;
};

}  // namespace sphx
