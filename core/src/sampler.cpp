#include "sphx/sampler.hpp"

#include <cmath>
#include <stdexcept>

#include "sphx/random.hpp"

namespace sphx {

Positions samplePlummer(const PlummerModel& model, std::size_t n, std::uint64_t seed) {
  if (n == 0) throw std::invalid_argument("the number of particles N must be > 0");
  // q(r_t) = 1 untruncated; the uniform ball is shrunk to radius q(r_t)^(1/2) = f_t^(1/3).
  const double qt = model.truncated() ? model.massVariable(model.truncation()) : 1.0;
  const double scale = model.rc() * std::sqrt(qt);
  SplitMix64 rng(seed);
  Positions out(3, static_cast<Eigen::Index>(n));
  for (Eigen::Index i = 0; i < out.cols();) {
    // Rejection from the cube [-1,1)³: exact arithmetic, no trigonometry.
    const double x = 2.0 * rng.uniform() - 1.0;
    const double y = 2.0 * rng.uniform() - 1.0;
    const double z = 2.0 * rng.uniform() - 1.0;
    const double s2 = x * x + y * y + z * z;
    if (s2 >= 1.0) continue;
    const double q = s2 * qt;                        // the mass variable of the mapped point
    const double factor = scale / std::sqrt(1.0 - q);  // r / |r̄| from eq. (13)
    out(0, i) = x * factor;
    out(1, i) = y * factor;
    out(2, i) = z * factor;
    ++i;
  }
  return out;
}

}  // namespace sphx
