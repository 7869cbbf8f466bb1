#pragma once
// The error of an approximate ∇P/ρ against the exact one, split as in eqs. (9)–(11).
#include <cstdint>
#include <string>

#include "sphx/types.hpp"

namespace sphx {

// Why a quantity is undefined. Undefined numbers are NaN and always come with a flag.
inline constexpr std::uint32_t kErrorOk = 0;
inline constexpr std::uint32_t kExactZero = 1U << 0U;     // |exact| = 0 (the centre): relative errors undefined
inline constexpr std::uint32_t kZeroEstimate = 1U << 1U;  // estimate exactly 0 (no neighbours): n_a, E_dir undefined
inline constexpr std::uint32_t kNonFinite = 1U << 2U;     // an input vector is not finite: nothing is defined

struct ErrorTerms {
  double eR;        // eq. (9):  |e − a| / |e|
  double eMod;      // eq. (11): ||e| − |a|| / |e|
  double eDir;      // eq. (11): |n_e − n_a|
  double cosTheta;  // n_e · n_a
  std::uint32_t flags;
};

// e is the exact field, a the approximation.
ErrorTerms decomposeError(const Vec3& exact, const Vec3& approx) noexcept;

// "ok", or the set flags joined by '|' (exact_zero|zero_estimate|non_finite).
std::string errorFlagNames(std::uint32_t flags);

}  // namespace sphx
