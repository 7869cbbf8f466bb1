// ln ρ_j(h_k) and its slope at every grid value for every kernel of kernel.hpp other than eq. (2)'s (which
// sweep_density.cpp keeps in its own faster form), exact at the grid values as that one is.
//
// On each piece [lo, hi) of the kernel (in units of h), with its middle μ = (lo + hi)/2, f(v) is a
// polynomial Σ_p d_p (v − μ)^p, so Σ_l m_l f(r_l/h) over the distances in [lo·h, hi·h) is
// Σ_p d_p h^(−p) Σ m (r − μh)^p: moments about the piece's middle. Expanded about its middle, each piece is
// well conditioned (|v − μ| ≤ half its width); about 0 the Wendland C6 polynomial cancels by 3·10⁴ and the
// table would be good to only 3·10⁻¹⁰.
// Every piece edge β·h_k is a boundary of one log grid: with β = φ·2^e (1 ≤ φ < 2) and h_k = h_0 2^(k/m),
// β h_k = φ h_0 2^((k + e·m)/m). So one histogram per distinct φ (a "family": φ = 1 for every edge of M4,
// M6's 1 and 2, M5's 1/2 and the Wendland kernels' support 2; 1.5 for M6's 3 and M5's 3/2; 1.25 for M5's
// 5/2) holds each bin's moments about its own lower edge. From one grid value to the next each piece's
// moments slide: the centre moves by μ(h_{k+1} − h_k) (a binomial shift by a few % of h), one bin enters at
// the top and one leaves at the bottom, each shifted from its lower edge to the centre (a short,
// well-conditioned shift). The slope uses d/dh [h⁻³ f(r/h)] = −h⁻⁴ (3f + v f'), expanded the same way.
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "density_binning.hpp"
#include "sphx/sweep.hpp"
#include "vector_math.hpp"

namespace sphx {

namespace {

constexpr int kMaxMoments = 12;  // wendland-c6: degree 11

// An edge of a piece: its family and the shift e of its boundary index.
struct Edge {
  std::size_t family = 0;
  int shift = 0;
  bool zero = false;  // the edge v = 0: no distance lies below it
};

struct Families {
  std::vector<double> phi;  // 1 ≤ φ < 2, φ = 1 first when present
  int lowShift = 0, highShift = 0;
};

Edge edgeOf(double beta, Families& f) {
  if (beta == 0.0) return {0, 0, true};
  int e = 0;
  double phi = beta;
  while (phi >= 2.0) phi *= 0.5, ++e;
  while (phi < 1.0) phi *= 2.0, --e;
  std::size_t i = 0;
  while (i < f.phi.size() && f.phi[i] != phi) ++i;
  if (i == f.phi.size()) f.phi.push_back(phi);
  f.lowShift = std::min(f.lowShift, e);
  f.highShift = std::max(f.highShift, e);
  return {i, e, false};
}

template <int P>
struct MomentsOf {
  std::array<double, P> s{};
};

// Each distance into its exact bin (the guess raised against the boundaries) and its moments
// m (r − lower edge)^p into one of kCopies interleaved histograms.
constexpr std::size_t kCopies = 4;
template <int P>
void binMomentsOf(const double* d2buf, const double* rbuf, const std::int32_t* guess, const double* mass,
                  double unitMass, std::size_t n, const double* upper, const double* lowerEdge, std::int32_t nbi,
                  MomentsOf<P>* copies) {
  for (std::size_t l = 0; l < n; ++l) {
    const double d2 = d2buf[l];
    auto i = static_cast<std::size_t>(std::clamp<std::int32_t>(guess[l] + 1, 0, nbi));
    while (d2 >= upper[i]) ++i;
    if (i == static_cast<std::size_t>(nbi)) continue;  // beyond the largest edge: no piece holds it
    MomentsOf<P>& h = copies[i * kCopies + (l % kCopies)];
    const double x = rbuf[l] - lowerEdge[i];
    double w = mass != nullptr ? mass[l] : unitMass;
    for (int p = 0; p < P; ++p) {
      h.s[static_cast<std::size_t>(p)] += w;
      w *= x;
    }
  }
}

// a += sign · b
template <int P>
void accumulate(MomentsOf<P>& a, const MomentsOf<P>& b, double sign = 1.0) {
  for (std::size_t p = 0; p < static_cast<std::size_t>(P); ++p) a.s[p] += sign * b.s[p];
}

// Binomial coefficients C(p, q) for p, q < P.
template <int P>
std::array<std::array<double, P>, P> binomials() {
  std::array<std::array<double, P>, P> c{};
  for (int p = 0; p < P; ++p) {
    c[static_cast<std::size_t>(p)][0] = 1.0;
    for (int q = 1; q <= p; ++q)
      c[static_cast<std::size_t>(p)][static_cast<std::size_t>(q)] =
          c[static_cast<std::size_t>(p - 1)][static_cast<std::size_t>(q - 1)] +
          (q < p ? c[static_cast<std::size_t>(p - 1)][static_cast<std::size_t>(q)] : 0.0);
  }
  return c;
}

// Moments about a point a into moments about a + delta: Σ m (x − δ)^p = Σ_q C(p,q) (−δ)^(p−q) Σ m x^q.
template <int P>
MomentsOf<P> shifted(const MomentsOf<P>& in, double delta, const std::array<std::array<double, P>, P>& binom) {
  std::array<double, P> pw{};
  pw[0] = 1.0;
  for (std::size_t q = 1; q < static_cast<std::size_t>(P); ++q) pw[q] = pw[q - 1] * -delta;
  MomentsOf<P> out;
  for (std::size_t p = 0; p < static_cast<std::size_t>(P); ++p) {
    double s = 0.0;
    for (std::size_t q = 0; q <= p; ++q) s += binom[p][q] * pw[p - q] * in.s[q];
    out.s[p] = s;
  }
  return out;
}

template <int P>
DensityTable buildWithMoments(const ParticleSet& particles, const HGrid& grid, const std::vector<KernelPiece>& pieces,
                              double norm, const WorkControl& control) {
  const std::size_t n = particles.size();
  CancelPoll poll(control, "densities", n);
  const std::size_t kCount = grid.size();
  const auto m = grid.perOctave();
  // The families and, per piece, its two edges.
  Families fam;
  std::vector<std::array<Edge, 2>> edges;
  for (const KernelPiece& pc : pieces) edges.push_back({edgeOf(pc.lo, fam), edgeOf(pc.hi, fam)});
  // Family f's boundaries φ_f h_0 2^(b/m) for b = lowShift·m … (kCount − 1) + highShift·m, from the grid's
  // own values (halved where b < 0), so that φ = 1 lands on the grid exactly.
  const int bLo = fam.lowShift * m;
  const auto nBounds = static_cast<std::size_t>(static_cast<long>(kCount) - 1 + fam.highShift * m - bLo + 1);
  const std::vector<double>& hb = grid.bounds();
  const auto boundary = [&](int b) {
    double scale = 1.0;
    while (b < 0) b += m, scale *= 0.5;
    return hb[static_cast<std::size_t>(b)] * scale;
  };
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // upper[f][i]: bin i = [B(i − 1), B(i)) of family f (i = 0: below the first), squared; the last is ∞.
  std::vector<std::vector<double>> upper(fam.phi.size(), std::vector<double>(nBounds + 1, kInf));
  for (std::size_t f = 0; f < fam.phi.size(); ++f)
    for (std::size_t i = 0; i < nBounds; ++i) {
      const double b = fam.phi[f] * boundary(bLo + static_cast<int>(i));
      upper[f][i] = b * b;
    }
  const auto nbi = static_cast<std::int32_t>(nBounds);
  const double halfM = 0.5 * m;
  const PositionsView x = particles.positions();
  const Eigen::VectorXd& mass = particles.masses();
  const Eigen::VectorXd px = x.row(0).transpose(), py = x.row(1).transpose(), pz = x.row(2).transpose();
  const bool equalMasses = (mass.array() == mass[0]).all();
  const double* massd = equalMasses ? nullptr : mass.data();

  DensityTable t;
  t.layout = SweepTableLayout{n, kCount};
  t.lnRho.resize(t.layout.size());
  t.slope.resize(t.layout.size());
  struct Buffers {
    std::vector<MomentsOf<P>> copies;
    std::vector<std::vector<MomentsOf<P>>> hist;  // per family: bin i's moments about its lower edge
    std::vector<double> rho, lnRho, d2buf, rbuf, F, G;
    std::vector<std::int32_t> guess;
  };
  std::vector<Buffers> buffers(static_cast<std::size_t>(omp_get_max_threads()));
  for (Buffers& b : buffers) {
    b.F.resize(kCount);
    b.G.resize(kCount);
    b.copies.resize(kCopies * (nBounds + 1));
    b.hist.assign(fam.phi.size(), std::vector<MomentsOf<P>>(nBounds + 1));
    b.rho.resize(kCount);
    b.lnRho.resize(kCount);
    b.d2buf.resize(n);
    b.rbuf.resize(n);
    b.guess.resize(n);
  }
  // The coefficients of f and of 3f + v f' per piece about its middle, padded to P.
  // f = Σ d_q u^q with u = v − μ, so v f' = (μ + u) Σ q d_q u^(q−1) and 3f + v f' has the coefficients
  // (3 + q) d_q + μ (q + 1) d_(q+1).
  std::vector<std::array<double, P>> cf(pieces.size()), cg(pieces.size());
  std::vector<double> mid(pieces.size());
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    const std::vector<double>& d = pieces[i].c;
    if (d.size() > static_cast<std::size_t>(P)) throw std::logic_error("kernel degree above the moments");
    mid[i] = 0.5 * (pieces[i].lo + pieces[i].hi);
    for (std::size_t q = 0; q < d.size(); ++q) {
      cf[i][q] = d[q];
      cg[i][q] = (3.0 + static_cast<double>(q)) * d[q] + (q + 1 < d.size() ? mid[i] * static_cast<double>(q + 1) * d[q + 1] : 0.0);
    }
  }
  // Each bin's lower edge per family (0 for the bin below the first boundary).
  std::vector<std::vector<double>> lowerEdge(fam.phi.size(), std::vector<double>(nBounds + 1, 0.0));
  for (std::size_t f = 0; f < fam.phi.size(); ++f)
    for (std::size_t i = 1; i <= nBounds; ++i) lowerEdge[f][i] = std::sqrt(upper[f][i - 1]);
  const auto binom = binomials<P>();
#pragma omp parallel
  {
    Buffers& mine = buffers[static_cast<std::size_t>(omp_get_thread_num())];
#pragma omp for schedule(dynamic, 16)
    for (std::size_t j = 0; j < n; ++j) {
      if (poll.stop()) continue;
      const auto je = static_cast<Eigen::Index>(j);
      detail::distancesTo(px[je], py[je], pz[je], px.data(), py.data(), pz.data(), n, mine.d2buf.data(),
                          mine.rbuf.data());
      for (std::size_t f = 0; f < fam.phi.size(); ++f) {
        std::fill(mine.copies.begin(), mine.copies.end(), MomentsOf<P>{});
        detail::binGuesses(mine.d2buf.data(), n, 1.0 / upper[f][0], halfM, mine.guess.data());
        binMomentsOf<P>(mine.d2buf.data(), mine.rbuf.data(), mine.guess.data(), massd, mass[0], n, upper[f].data(),
                        lowerEdge[f].data(), nbi, mine.copies.data());
        std::vector<MomentsOf<P>>& hist = mine.hist[f];
        for (std::size_t i = 0; i <= nBounds; ++i) {
          MomentsOf<P> sum;
          for (std::size_t c = 0; c < kCopies; ++c) accumulate(sum, mine.copies[i * kCopies + c]);
          hist[i] = sum;
        }
      }
      // The bin index (into hist) just above an edge at grid value k: distances below the edge lie in
      // the bins before it.
      const auto binAt = [&](const Edge& e, std::size_t k) {
        return static_cast<std::size_t>(static_cast<long>(k) + e.shift * m - bLo) + 1;
      };
      // Each piece's moments about its centre μ h_k, slid from k to k + 1.
      for (std::size_t i = 0; i < pieces.size(); ++i) {
        const Edge& lo = edges[i][0];
        const Edge& hi = edges[i][1];
        const std::vector<MomentsOf<P>>& hiHist = mine.hist[hi.family];
        const std::vector<double>& hiEdge = lowerEdge[hi.family];
        MomentsOf<P> run;
        double centre = mid[i] * grid.h(0);
        {
          // At k = 0: every bin from the lower edge (or 0) to the upper, each shifted to the centre.
          const std::size_t from = lo.zero ? 0 : binAt(lo, 0);
          const std::size_t to = binAt(hi, 0);
          const std::vector<MomentsOf<P>>& fromHist = lo.zero ? hiHist : mine.hist[lo.family];
          const std::vector<double>& fromEdge = lo.zero ? hiEdge : lowerEdge[lo.family];
          if (lo.zero || lo.family == hi.family) {
            for (std::size_t b = from; b < to; ++b) accumulate(run, shifted<P>(hiHist[b], centre - hiEdge[b], binom));
          } else {
            // Edges of two families: the upper family's bins below the upper edge, less the lower family's
            // below the lower edge.
            for (std::size_t b = 0; b < to; ++b) accumulate(run, shifted<P>(hiHist[b], centre - hiEdge[b], binom));
            for (std::size_t b = 0; b < from; ++b) accumulate(run, shifted<P>(fromHist[b], centre - fromEdge[b], binom), -1.0);
          }
        }
        for (std::size_t k = 0; k < kCount; ++k) {
          if (k > 0) {
            const double next = mid[i] * grid.h(k);
            run = shifted<P>(run, next - centre, binom);
            centre = next;
            const std::size_t in = binAt(hi, k) - 1;  // the bin [hi h_{k−1}, hi h_k)
            accumulate(run, shifted<P>(hiHist[in], centre - hiEdge[in], binom));
            if (!lo.zero) {
              const std::size_t out = binAt(lo, k) - 1;  // the bin [lo h_{k−1}, lo h_k)
              accumulate(run, shifted<P>(mine.hist[lo.family][out], centre - lowerEdge[lo.family][out], binom), -1.0);
            }
          }
          const double ih = 1.0 / grid.h(k);
          double fp = 0.0, gp = 0.0, scale = 1.0;
          for (std::size_t p = 0; p < static_cast<std::size_t>(P); ++p) {
            fp += cf[i][p] * run.s[p] * scale;
            gp += cg[i][p] * run.s[p] * scale;
            scale *= ih;
          }
          mine.F[k] = (i == 0 ? 0.0 : mine.F[k]) + fp;
          mine.G[k] = (i == 0 ? 0.0 : mine.G[k]) + gp;
        }
      }
      for (std::size_t k = 0; k < kCount; ++k) {
        const double ih = 1.0 / grid.h(k);
        mine.rho[k] = mine.F[k] * ih * ih * ih * norm;  // eq. (4)
        t.slope[t.layout.index(k, j)] = -mine.G[k] / mine.F[k];
      }
      detail::logOf(mine.rho.data(), mine.lnRho.data(), kCount);
      for (std::size_t k = 0; k < kCount; ++k) t.lnRho[t.layout.index(k, j)] = mine.lnRho[k];
      for (std::size_t k = kCount; k < t.layout.blocks() * kSweepBlock; ++k)
        t.lnRho[t.layout.index(k, j)] = t.slope[t.layout.index(k, j)] = 0.0;
    }
  }
  poll.finish();
  return t;
}

}  // namespace

DensityTable buildDensityTable(const ParticleSet& particles, const HGrid& grid, KernelKind kernel,
                               const WorkControl& control) {
  if (kernel == KernelKind::M4) return buildDensityTable(particles, grid, control);
  const std::vector<KernelPiece> pieces = kernelPieces(kernel, true);
  std::size_t degree = 0;
  for (const KernelPiece& p : pieces) degree = std::max(degree, p.c.size());
  const double norm = kernelConstants(kernel).norm;
  if (degree <= 6) return buildWithMoments<6>(particles, grid, pieces, norm, control);
  if (degree <= 9) return buildWithMoments<9>(particles, grid, pieces, norm, control);
  if (degree <= static_cast<std::size_t>(kMaxMoments))
    return buildWithMoments<kMaxMoments>(particles, grid, pieces, norm, control);
  throw std::logic_error("kernel degree above the density table's moments");
}

}  // namespace sphx
