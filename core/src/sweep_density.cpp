// ln ρ_j(h_k) and its slope at every grid value, from one histogram of distances per particle.
//
// With v = r/h, eq. (2) is W = f(v)/(π h³), f = 1 − 3v²/2 + 3v³/4 (v < 1), (2 − v)³/4 (1 ≤ v < 2). Summed
// over the neighbours of j, Σ m f(r/h) is a cubic in 1/h whose coefficients are the mass-weighted moments
// Σ m r^p (p = 0…3) of the distances below h and between h and 2h. Because h_{k+m} = 2h_k, both ranges
// are unions of grid cells, so one histogram of moments per particle gives ρ_j at every grid value.
// The slope uses d/dh [h⁻³ f(r/h)] = −h⁻⁴ (3f + v f'), also a cubic in v:
//   3f + v f' = 3 − 15v²/2 + 9v³/2 (v < 1),  6 − 12v + 15v²/2 − 3v³/2 (1 ≤ v < 2).
#include <omp.h>

#include <bit>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "sphx/sweep.hpp"
#include "sweep_internal.hpp"
#include "density_binning.hpp"
#include "vector_math.hpp"

namespace sphx {

namespace detail {

// |x_j − x_l|² and |x_j − x_l| from (xj, yj, zj) to every particle l, for AVX-512, AVX2 and baseline x86-64.
__attribute__((target_clones("avx512f", "avx2", "default"))) void distancesTo(
    double xj, double yj, double zj, const double* px, const double* py, const double* pz, std::size_t n,
    double* d2buf, double* rbuf) {
  for (std::size_t l = 0; l < n; ++l) {
    const double dx = xj - px[l], dy = yj - py[l], dz = zj - pz[l];
    const double d2 = dx * dx + dy * dy + dz * dz;
    d2buf[l] = d2;
    rbuf[l] = std::sqrt(d2);
  }
}

// binGuess of every d² on the grid whose first boundary is 1/√inv0 (m = 2·halfM per octave).
__attribute__((target_clones("avx512f", "avx2", "default"))) void binGuesses(
    const double* d2buf, std::size_t n, double inv0, double halfM, std::int32_t* guess) {
  for (std::size_t l = 0; l < n; ++l) guess[l] = binGuess(d2buf[l] * inv0, halfM);
}

}  // namespace detail

namespace {

struct Moments {
  double c = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
};

// Distances, their square roots and bin guesses from particle (xj, yj, zj) to every particle: the
// vectorisable part of the pass (density_binning.hpp).
void distancesFrom(double xj, double yj, double zj, const double* px, const double* py, const double* pz,
                   std::size_t n, double inv0, double halfM, double* d2buf, double* rbuf, std::int32_t* guess) {
  detail::distancesTo(xj, yj, zj, px, py, pz, n, d2buf, rbuf);
  detail::binGuesses(d2buf, n, inv0, halfM, guess);
}

// Each distance into its exact bin (the guess raised against the boundaries) and its mass-weighted
// moments into one of kCopies interleaved histograms; unweighted where mass is null (equal masses, which
// the caller applies once per bin: a load and four multiplies fewer per distance).
constexpr std::size_t kCopies = 4;
template <bool kWeighted>
__attribute__((always_inline)) inline void binMomentsOf(const double* __restrict d2buf, const double* __restrict rbuf,
                                                        const std::int32_t* __restrict guess,
                                                        const double* __restrict mass, std::size_t n,
                                                        const double* __restrict upper, std::int32_t nbi,
                                                        Moments* __restrict copies) {
  for (std::size_t l = 0; l < n; ++l) {
    const double d2 = d2buf[l];
    auto i = static_cast<std::size_t>(std::clamp<std::int32_t>(guess[l] + 1, 0, nbi));
    while (d2 >= upper[i]) ++i;  // from below to the exact bin; the infinite last bound ends the loop
    Moments& h = copies[i * kCopies + (l % kCopies)];
    const double r = rbuf[l];
    if constexpr (kWeighted) {
      const double ml = mass[l];
      h.c += ml;
      h.s1 += ml * r;
      h.s2 += ml * d2;
      h.s3 += ml * r * d2;
    } else {
      h.c += 1.0;
      h.s1 += r;
      h.s2 += d2;
      h.s3 += r * d2;
    }
  }
}
__attribute__((target_clones("avx512f", "avx2", "default"))) void binMoments(
    const double* __restrict d2buf, const double* __restrict rbuf, const std::int32_t* __restrict guess,
    const double* __restrict mass, std::size_t n, const double* __restrict upper, std::int32_t nbi,
    Moments* __restrict copies) {
  if (mass != nullptr)
    binMomentsOf<true>(d2buf, rbuf, guess, mass, n, upper, nbi, copies);
  else
    binMomentsOf<false>(d2buf, rbuf, guess, mass, n, upper, nbi, copies);
}

}  // namespace

DensityTable buildDensityTable(const ParticleSet& particles, const HGrid& grid, const WorkControl& control) {
  return buildDensityTable(particles, grid, KernelKind::M4, control, nullptr);
}

DensityTable detail::buildDensityTableM4(const ParticleSet& particles, const HGrid& grid, const WorkControl& control,
                                         const IdList* rows) {
  const std::size_t n = particles.size();
  const std::size_t nRows = rows != nullptr ? rows->size() : n;
  CancelPoll poll(control, "densities", nRows);
  const std::size_t kCount = grid.size();
  const auto m = static_cast<std::size_t>(grid.perOctave());
  const std::vector<double>& b2 = grid.bounds2();
  const auto nb = static_cast<long>(b2.size());  // boundaries 0 … nb−1; bins −1 … nb−2 kept
  const double inv0 = 1.0 / b2[0];
  const double halfM = 0.5 * grid.perOctave();
  // Bin i = b + 1 holds [b2[i − 1], upper[i] = b2[i]): i = 0 everything below h_0, i = nb everything
  // beyond the largest support (dropped). Its infinite upper end is the sentinel of the correction loop.
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> upper(static_cast<std::size_t>(nb) + 1);
  for (std::size_t i = 0; i <= static_cast<std::size_t>(nb); ++i) upper[i] = i == static_cast<std::size_t>(nb) ? kInf : b2[i];
  const auto nbi = static_cast<std::int32_t>(nb);
  const PositionsView x = particles.positions();
  const Eigen::VectorXd& mass = particles.masses();
  // Structure of arrays, so the distance loop streams three contiguous arrays.
  const Eigen::VectorXd px = x.row(0).transpose(), py = x.row(1).transpose(), pz = x.row(2).transpose();
  const double* pxd = px.data();
  const double* pyd = py.data();
  const double* pzd = pz.data();
  // Equal masses (the usual case): unweighted moments, scaled by the one mass per bin below.
  const bool equalMasses = (mass.array() == mass[0]).all();
  const double* massd = equalMasses ? nullptr : mass.data();
  const double binMass = equalMasses ? mass[0] : 1.0;

  DensityTable t;
  t.layout = SweepTableLayout{nRows, kCount};
  // Every entry is written below, the lanes past the last grid value with 0 (a cancelled table is thrown
  // away), so the tables are not zeroed first.
  t.lnRho.resize(t.layout.size());
  t.slope.resize(t.layout.size());
  // Each thread's buffers, allocated here (an allocation failing inside the parallel region could not
  // be reported). kCopies interleaved histograms, so consecutive distances in one bin do not wait on each
  // other's stores; hist[b + 1]: bin b, hist[0]: below h_0.
  struct Buffers {
    std::vector<Moments> copies, hist;
    std::vector<double> rho, lnRho, d2buf, rbuf;
    std::vector<std::int32_t> guess;
  };
  std::vector<Buffers> buffers(static_cast<std::size_t>(omp_get_max_threads()));
  for (Buffers& b : buffers) {
    b.copies.resize(kCopies * (static_cast<std::size_t>(nb) + 1));  // + the overflow bin
    b.hist.resize(static_cast<std::size_t>(nb));
    b.rho.resize(kCount);
    b.lnRho.resize(kCount);
    b.d2buf.resize(n);
    b.rbuf.resize(n);
    b.guess.resize(n);
  }
#pragma omp parallel
  {
    Buffers& mine = buffers[static_cast<std::size_t>(omp_get_thread_num())];
    std::vector<Moments>& copies = mine.copies;
    std::vector<Moments>& hist = mine.hist;
    std::vector<double>& rho = mine.rho;
    std::vector<double>& lnRho = mine.lnRho;
    std::vector<double>& d2buf = mine.d2buf;
    std::vector<double>& rbuf = mine.rbuf;
    std::vector<std::int32_t>& guess = mine.guess;
#pragma omp for schedule(dynamic, 16)
    for (std::size_t row = 0; row < nRows; ++row) {
      if (poll.stop()) continue;  // an OpenMP loop cannot break: the rest is skipped
      const std::size_t j = rows != nullptr ? (*rows)[row] : row;
      std::fill(copies.begin(), copies.end(), Moments{});
      const double xj = px[static_cast<Eigen::Index>(j)], yj = py[static_cast<Eigen::Index>(j)],
                   zj = pz[static_cast<Eigen::Index>(j)];
      // Two passes the compiler can vectorise (distances, then a bin guess from their bits), then the
      // exact bin and the moments.
      distancesFrom(xj, yj, zj, pxd, pyd, pzd, n, inv0, halfM, d2buf.data(), rbuf.data(), guess.data());
      binMoments(d2buf.data(), rbuf.data(), guess.data(), massd, n, upper.data(), nbi, copies.data());
      for (std::size_t i = 0; i < hist.size(); ++i) {
        Moments sum;
        for (std::size_t c = 0; c < kCopies; ++c) {
          const Moments& part = copies[i * kCopies + c];
          sum.c += part.c;
          sum.s1 += part.s1;
          sum.s2 += part.s2;
          sum.s3 += part.s3;
        }
        hist[i] = {binMass * sum.c, binMass * sum.s1, binMass * sum.s2, binMass * sum.s3};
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
        rho[k] = f * ih3 * std::numbers::inv_pi;  // eq. (4)
        t.slope[t.layout.index(k, row)] = -g / f;
      }
      detail::logOf(rho.data(), lnRho.data(), kCount);
      for (std::size_t k = 0; k < kCount; ++k) t.lnRho[t.layout.index(k, row)] = lnRho[k];
      for (std::size_t k = kCount; k < t.layout.blocks() * kSweepBlock; ++k)  // the lanes past the grid hold 0
        t.lnRho[t.layout.index(k, row)] = t.slope[t.layout.index(k, row)] = 0.0;
    }
  }
  poll.finish();
  return t;
}

}  // namespace sphx
