// ln ρ_j(h_k) and its slope at every grid value, from one histogram of distances per particle.
//
// With v = r/h, eq. (2) is W = f(v)/(π h³), f = 1 − 3v²/2 + 3v³/4 (v < 1), (2 − v)³/4 (1 ≤ v < 2). Summed
// over the neighbours of j, Σ m f(r/h) is a cubic in 1/h whose coefficients are the mass-weighted moments
// Σ m r^p (p = 0…3) of the distances below h and between h and 2h. Because h_{k+m} = 2h_k, both ranges
// are unions of grid cells, so one histogram of moments per particle gives ρ_j at every grid value.
// The slope uses d/dh [h⁻³ f(r/h)] = −h⁻⁴ (3f + v f'), also a cubic in v:
//   3f + v f' = 3 − 15v²/2 + 9v³/2 (v < 1),  6 − 12v + 15v²/2 − 3v³/2 (1 ≤ v < 2).
#include <bit>
#include <cmath>
#include <numbers>

#include "sphx/sweep.hpp"

namespace sphx {

namespace {

struct Moments {
  double c = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
};

// A fast guess of floor(m · log2(r/h0)) from the bits of d²/h0²; the caller corrects it exactly.
inline long binGuess(double scaled2, double halfM) {
  const auto bits = std::bit_cast<std::uint64_t>(scaled2);
  const auto e = static_cast<long>(bits >> 52U) - 1023;
  const double f = std::bit_cast<double>((bits & 0x000fffffffffffffULL) | 0x3ff0000000000000ULL) - 1.0;
  const double log2 = static_cast<double>(e) + f * (1.3465 - 0.3465 * f);  // |error| < 0.01
  return static_cast<long>(std::floor(halfM * log2));
}

}  // namespace

DensityTable buildDensityTable(const ParticleSet& particles, const HGrid& grid) {
  const std::size_t n = particles.size();
  const std::size_t kCount = grid.size();
  const auto m = static_cast<std::size_t>(grid.perOctave());
  const std::vector<double>& b2 = grid.bounds2();
  const auto nb = static_cast<long>(b2.size());  // boundaries 0 … nb−1; bins −1 … nb−2 kept
  const double inv0 = 1.0 / b2[0];
  const double halfM = 0.5 * grid.perOctave();
  const double far2 = b2.back();
  const Positions& x = particles.positions();
  const Eigen::VectorXd& mass = particles.masses();
  // Structure of arrays, so the distance loop streams three contiguous arrays.
  const Eigen::VectorXd px = x.row(0).transpose(), py = x.row(1).transpose(), pz = x.row(2).transpose();

  DensityTable t;
  t.n = n;
  t.k = kCount;
  t.lnRho.resize(n * kCount);
  t.slope.resize(n * kCount);
#pragma omp parallel
  {
    std::vector<Moments> hist(static_cast<std::size_t>(nb));  // hist[b + 1]: bin b, hist[0]: below h_0
#pragma omp for schedule(dynamic, 16)
    for (std::size_t j = 0; j < n; ++j) {
      std::fill(hist.begin(), hist.end(), Moments{});
      const double xj = px[static_cast<Eigen::Index>(j)], yj = py[static_cast<Eigen::Index>(j)],
                   zj = pz[static_cast<Eigen::Index>(j)];
      for (Eigen::Index l = 0; l < static_cast<Eigen::Index>(n); ++l) {
        const double dx = xj - px[l], dy = yj - py[l], dz = zj - pz[l];
        const double d2 = dx * dx + dy * dy + dz * dz;
        if (d2 >= far2) continue;
        long b = d2 < b2[0] ? -1 : std::min(binGuess(d2 * inv0, halfM), nb - 2);
        while (b + 1 < nb - 1 && d2 >= b2[static_cast<std::size_t>(b + 1)]) ++b;
        while (b >= 0 && d2 < b2[static_cast<std::size_t>(b)]) --b;
        Moments& h = hist[static_cast<std::size_t>(b + 1)];
        const double ml = mass[l];
        const double r = std::sqrt(d2);
        h.c += ml;
        h.s1 += ml * r;
        h.s2 += ml * d2;
        h.s3 += ml * r * d2;
      }
      // Prefix sums: hist[i] then holds the moments of every distance below h_i (i ≥ 0 … boundary i).
      for (std::size_t i = 1; i < hist.size(); ++i) {
        hist[i].c += hist[i - 1].c;
        hist[i].s1 += hist[i - 1].s1;
        hist[i].s2 += hist[i - 1].s2;
        hist[i].s3 += hist[i - 1].s3;
      }
      for (std::size_t k = 0; k < kCount; ++k) {
        const double h = grid.h(k);
        const double ih = 1.0 / h, ih2 = ih * ih, ih3 = ih2 * ih;
        const Moments& in = hist[k];         // r < h_k
        const Moments& sup = hist[k + m];    // r < 2h_k
        const double c2 = sup.c - in.c, t1 = sup.s1 - in.s1, t2 = sup.s2 - in.s2, t3 = sup.s3 - in.s3;
        const double f = in.c - 1.5 * in.s2 * ih2 + 0.75 * in.s3 * ih3 +
                         (2.0 * c2 - 3.0 * t1 * ih + 1.5 * t2 * ih2 - 0.25 * t3 * ih3);
        const double g = 3.0 * in.c - 7.5 * in.s2 * ih2 + 4.5 * in.s3 * ih3 +
                         (6.0 * c2 - 12.0 * t1 * ih + 7.5 * t2 * ih2 - 1.5 * t3 * ih3);
        t.lnRho[k * n + j] = std::log(f * ih3 * std::numbers::inv_pi);  // eq. (4)
        t.slope[k * n + j] = -g / f;
      }
    }
  }
  return t;
}

}  // namespace sphx
