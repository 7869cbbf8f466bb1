#include "sphx/errors.hpp"

#include <cmath>
#include <limits>

namespace sphx {

ErrorTerms decomposeError(const Vec3& exact, const Vec3& approx) noexcept {
  constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
  if (!exact.allFinite() || !approx.allFinite()) return {kNan, kNan, kNan, kNan, kNonFinite};
  const double ne = exact.norm();
  const double na = approx.norm();
  std::uint32_t flags = kErrorOk;
  if (ne == 0.0) flags |= kExactZero;
  if (na == 0.0) flags |= kZeroEstimate;
  ErrorTerms t{kNan, kNan, kNan, kNan, flags};
  if (ne > 0.0) {
    t.eR = (exact - approx).norm() / ne;  // eq. (9)
    t.eMod = std::fabs(ne - na) / ne;     // eq. (11): |n_a| = 1, so E_mod is the modulus ratio
  }
  if (ne > 0.0 && na > 0.0) {
    const Vec3 de = exact / ne;
    const Vec3 da = approx / na;
    t.eDir = (de - da).norm();  // eq. (11)
    t.cosTheta = de.dot(da);
  }
  return t;
}

std::string errorFlagNames(std::uint32_t flags) {
  if (flags == kErrorOk) return "ok";
  std::string s;
  const auto add = [&s](const char* name) {
    if (!s.empty()) s.push_back('|');
    s.append(name);
  };
  if ((flags & kExactZero) != 0U) add("exact_zero");
  if ((flags & kZeroEstimate) != 0U) add("zero_estimate");
  if ((flags & kNonFinite) != 0U) add("non_finite");
  return s;
}

}  // namespace sphx
