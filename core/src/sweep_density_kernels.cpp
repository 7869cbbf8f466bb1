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
// well-conditioned shift). The moments are kept in units of h_k, R_p = Σ m ((r − μh_k)/h_k)^p, so that a
// step is a constant matrix: u' = (r − μh_{k+1})/h_{k+1} = ρ u − μ(1 − ρ) with ρ = h_k/h_{k+1}, and a bin
// entering with its lower edge e = β h_k has u' = ρ x/h_k + (e − μh_{k+1})/h_{k+1}. Both coefficients
// repeat exactly every m steps (h_{k+m} = 2h_k exactly), so m matrices per piece serve the whole grid, each
// built from the grid's own values: no drift. The slope uses d/dh [h⁻³ f(r/h)] = −h⁻⁴ (3f + v f'),
// expanded the same way.
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "density_binning.hpp"
#include "sphx/sweep.hpp"
#include "sweep_internal.hpp"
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

// The first P moments, padded to whole vectors of 4 (the binning fills the padding with higher powers,
// which nothing reads).
constexpr std::size_t paddedMoments(int P) { return (static_cast<std::size_t>(P) + 3) / 4 * 4; }
template <int P>
struct MomentsOf {
  std::array<double, paddedMoments(P)> s{};
};

using Quad = double __attribute__((vector_size(4 * sizeof(double))));

// Each distance into its exact bin (the guess raised against the boundaries) and its moments
// m (r − lower edge)^p, p < 4·quads, into one of kCopies interleaved histograms of `stride` doubles per
// bin: the powers as (m, m x, m x², m x³) times 1, x⁴, x⁸, one vector each. Built for AVX-512, AVX2 and
// baseline x86-64.
// Two copies: successive distances that land in one bin do not wait on each other's stores, and a
// particle's histogram (≈ 530 bins × 96 B for wendland-c6) stays half the size of four copies' (measured at
// N = 10⁴, one thread: the wendland-c6 sweep 0.79–0.85 s with 2, 0.86–0.91 s with 1, 1.08–1.12 s with 4).
constexpr std::size_t kCopies = 2;
constexpr std::size_t kChunk = 512;  // distances per pass of distancesTo, binGuesses and binMomentsOf
template <std::size_t kQuads, bool kWeighted>
__attribute__((always_inline)) inline void binMomentsBody(const double* __restrict d2buf, const double* __restrict rbuf,
                                                         const std::int32_t* __restrict guess,
                                                         const double* __restrict mass, double unitMass, std::size_t n,
                                                         const double* __restrict upper,
                                                         const double* __restrict lowerEdge, std::int32_t nbi,
                                                         double* __restrict copies) {
  constexpr std::size_t kStride = 4 * kQuads;
  for (std::size_t l = 0; l < n; ++l) {
    const double d2 = d2buf[l];
    auto i = static_cast<std::size_t>(std::clamp<std::int32_t>(guess[l] + 1, 0, nbi));
    while (d2 >= upper[i]) ++i;
    if (i == static_cast<std::size_t>(nbi)) continue;  // beyond the largest edge: no piece holds it
    double* h = copies + (i * kCopies + (l % kCopies)) * kStride;
    const double x = rbuf[l] - lowerEdge[i];
    double w = unitMass;
    if constexpr (kWeighted) w = mass[l];
    const double x2 = x * x, wx = w * x;
    const Quad low = {w, wx, w * x2, wx * x2};
    Quad scale = low;
    const double x4 = x2 * x2;
    for (std::size_t q = 0; q < kQuads; ++q) {
      Quad acc;
      __builtin_memcpy(&acc, h + 4 * q, sizeof acc);
      acc += scale;
      __builtin_memcpy(h + 4 * q, &acc, sizeof acc);
      scale *= x4;
    }
  }
}
// The number of quads a compile-time constant (the loop over them unrolled, no branch per quad); the
// equal-mass case reads no mass.
template <std::size_t kQuads>
__attribute__((always_inline)) inline void binMomentsQuads(const double* d2buf, const double* rbuf,
                                                          const std::int32_t* guess, const double* mass,
                                                          double unitMass, std::size_t n, const double* upper,
                                                          const double* lowerEdge, std::int32_t nbi, double* copies) {
  if (mass != nullptr)
    binMomentsBody<kQuads, true>(d2buf, rbuf, guess, mass, unitMass, n, upper, lowerEdge, nbi, copies);
  else
    binMomentsBody<kQuads, false>(d2buf, rbuf, guess, mass, unitMass, n, upper, lowerEdge, nbi, copies);
}
__attribute__((target_clones("avx512f", "avx2", "default"))) void binMomentsOf(
    std::size_t quads, const double* d2buf, const double* rbuf, const std::int32_t* guess, const double* mass,
    double unitMass, std::size_t n, const double* upper, const double* lowerEdge, std::int32_t nbi, double* copies) {
  switch (quads) {
    case 1: binMomentsQuads<1>(d2buf, rbuf, guess, mass, unitMass, n, upper, lowerEdge, nbi, copies); break;
    case 2: binMomentsQuads<2>(d2buf, rbuf, guess, mass, unitMass, n, upper, lowerEdge, nbi, copies); break;
    case 3: binMomentsQuads<3>(d2buf, rbuf, guess, mass, unitMass, n, upper, lowerEdge, nbi, copies); break;
    default: throw std::logic_error("density moments: more than 12");
  }
}

// hist[i] = Σ_c copies[i·kCopies + c], `stride` doubles per bin, for bins 0 … bins − 1.
__attribute__((target_clones("avx512f", "avx2", "default"))) void mergeCopies(const double* __restrict copies,
                                                                              std::size_t bins, std::size_t stride,
                                                                              double* __restrict hist) {
  for (std::size_t i = 0; i < bins; ++i)
    for (std::size_t p = 0; p < stride; ++p) {
      double sum = 0.0;
      for (std::size_t c = 0; c < kCopies; ++c) sum += copies[(i * kCopies + c) * stride + p];
      hist[i * stride + p] = sum;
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

// A step matrix, column-major (M[q][p] takes moment q to moment p), zero-padded to kMaxMoments.
using Matrix = std::array<std::array<double, kMaxMoments>, kMaxMoments>;

// A piece's slide over the whole grid: its moments about its centre, in units of h_k, from k − 1 to k by
// run_k = S run + T_in (scale ∘ in) − T_out (scale ∘ leave), and F_k (+)= cf · run_k, G_k (+)= cg · run_k.
struct Slide {
  std::size_t kCount = 0, steps = 0;
  const Matrix *run = nullptr, *in = nullptr, *out = nullptr;  // per step s = (k − 1) mod m
  const double* scale = nullptr;  // h_{k−1}^(−q) for the step into k ≥ 1, kMaxMoments per step
  const double* enter = nullptr;  // the bin entering at k = 1, then the next bin per step
  const double* leave = nullptr;  // the bin leaving at k = 1, …; null: none leaves
  std::size_t stride = 0;         // doubles per bin
  const double *cf = nullptr, *cg = nullptr;  // the coefficients of f and of 3f + v f', P each
  const double* start = nullptr;  // the moments at k = 0, P of them
  bool first = false;             // the first piece writes F and G, the others add to them
  double *F = nullptr, *G = nullptr;
};

// Columns of 4 doubles, P a compile-time constant: the loops unroll, the lower triangle of each matrix
// (moment q feeds only the moments p ≥ q) is all that is multiplied, and the run stays in registers; two
// accumulators halve the chain from one step to the next. Built for AVX-512, AVX2 and baseline.
template <std::size_t P, bool kLeave>
__attribute__((always_inline)) inline void slideBody(const Slide& j) {
  constexpr std::size_t kBlocks = (P + 3) / 4;
  Quad run[kBlocks], cf[kBlocks] = {}, cg[kBlocks] = {};
  __builtin_memset(run, 0, sizeof run);
#pragma GCC unroll 12
  for (std::size_t q = 0; q < P; ++q) run[q / 4][q % 4] = j.start[q], cf[q / 4][q % 4] = j.cf[q], cg[q / 4][q % 4] = j.cg[q];
  std::size_t st = 0;
  for (std::size_t k = 0; k < j.kCount; ++k) {
    if (k > 0) {
      const Matrix& S = j.run[st];
      const Matrix& tIn = j.in[st];
      const Matrix& tOut = j.out[st];
      const double* sc = j.scale + (k - 1) * kMaxMoments;
      const double* e = j.enter + (k - 1) * j.stride;
      const double* l = kLeave ? j.leave + (k - 1) * j.stride : nullptr;
      Quad acc[2][kBlocks] = {};
#pragma GCC unroll 12
      for (std::size_t q = 0; q < P; ++q) {
        const double r = run[q / 4][q % 4], a = e[q] * sc[q];
        double b = 0.0;
        if constexpr (kLeave) b = l[q] * sc[q];
#pragma GCC unroll 3
        for (std::size_t blk = q / 4; blk < kBlocks; ++blk) {
          Quad s, ti;
          __builtin_memcpy(&s, &S[q][4 * blk], sizeof s);
          __builtin_memcpy(&ti, &tIn[q][4 * blk], sizeof ti);
          Quad t = s * r + ti * a;
          if constexpr (kLeave) {
            Quad to;
            __builtin_memcpy(&to, &tOut[q][4 * blk], sizeof to);
            t -= to * b;
          }
          acc[q % 2][blk] += t;
        }
      }
      for (std::size_t blk = 0; blk < kBlocks; ++blk) run[blk] = acc[0][blk] + acc[1][blk];
      if (++st == j.steps) st = 0;
    }
    Quad f = run[0] * cf[0], g = run[0] * cg[0];
    for (std::size_t blk = 1; blk < kBlocks; ++blk) f += run[blk] * cf[blk], g += run[blk] * cg[blk];
    const double fp = (f[0] + f[1]) + (f[2] + f[3]), gp = (g[0] + g[1]) + (g[2] + g[3]);
    j.F[k] = j.first ? fp : j.F[k] + fp;
    j.G[k] = j.first ? gp : j.G[k] + gp;
  }
}
template <std::size_t P>
__attribute__((always_inline)) inline void slideOf(const Slide& j) {
  if (j.leave != nullptr)
    slideBody<P, true>(j);
  else
    slideBody<P, false>(j);
}
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"))) void slide(std::size_t P, const Slide& j) {
  switch (P) {
    case 6: slideOf<6>(j); break;
    case 9: slideOf<9>(j); break;
    case 12: slideOf<12>(j); break;
    default: throw std::logic_error("density moments: no slide for this degree");
  }
}

template <int P>
DensityTable buildWithMoments(const ParticleSet& particles, const HGrid& grid, const std::vector<KernelPiece>& pieces,
                              double norm, const WorkControl& control, const IdList* rows) {
  const std::size_t n = particles.size();
  const std::size_t nRows = rows != nullptr ? rows->size() : n;
  CancelPoll poll(control, "densities", nRows);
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
  t.layout = SweepTableLayout{nRows, kCount};
  t.lnRho.resize(t.layout.size());
  t.slope.resize(t.layout.size());
  struct Buffers {
    std::vector<std::vector<MomentsOf<P>>> copies;  // per family
    std::vector<std::vector<MomentsOf<P>>> hist;  // per family: bin i's moments about its lower edge
    std::vector<double> rho, lnRho, d2buf, rbuf, F, G;
    std::vector<std::int32_t> guess;
  };
  std::vector<Buffers> buffers(static_cast<std::size_t>(omp_get_max_threads()));
  for (Buffers& b : buffers) {
    b.F.resize(kCount);
    b.G.resize(kCount);
    b.copies.assign(fam.phi.size(), std::vector<MomentsOf<P>>(kCopies * (nBounds + 1)));
    b.hist.assign(fam.phi.size(), std::vector<MomentsOf<P>>(nBounds + 1));
    b.rho.resize(kCount);
    b.lnRho.resize(kCount);
    b.d2buf.resize(kChunk);
    b.rbuf.resize(kChunk);
    b.guess.resize(kChunk);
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
  // Each bin's lower edge per family (0 for the bin below the first boundary): φ B, the very product
  // β h_k of the edge it starts at.
  std::vector<std::vector<double>> lowerEdge(fam.phi.size(), std::vector<double>(nBounds + 1, 0.0));
  for (std::size_t f = 0; f < fam.phi.size(); ++f)
    for (std::size_t i = 1; i <= nBounds; ++i) lowerEdge[f][i] = fam.phi[f] * boundary(bLo + static_cast<int>(i) - 1);
  const auto binom = binomials<P>();
  // The step matrices into grid value k, indexed by s = (k − 1) mod m, column-major (M[q][p] takes
  // moment q to moment p): per piece, the run's own (u' = ρu + c) and its entering and leaving bins'
  // (u' = ρ x/h_{k−1} + a, the bin's moments already scaled by h_{k−1}^(−q)).
  const auto mat = [&](double rho, double c) {
    Matrix out{};
    std::array<double, P> rp{}, cp{};
    rp[0] = cp[0] = 1.0;
    for (std::size_t q = 1; q < static_cast<std::size_t>(P); ++q) rp[q] = rp[q - 1] * rho, cp[q] = cp[q - 1] * c;
    for (std::size_t p = 0; p < static_cast<std::size_t>(P); ++p)
      for (std::size_t q = 0; q <= p; ++q) out[q][p] = binom[p][q] * rp[q] * cp[p - q];
    return out;
  };
  const auto steps = static_cast<std::size_t>(m);
  std::vector<std::vector<Matrix>> stepRun(pieces.size()), stepIn(pieces.size()), stepOut(pieces.size());
  for (std::size_t i = 0; i < pieces.size(); ++i)
    for (std::size_t st = 0; st < std::min(steps, kCount - 1); ++st) {
      const double h0 = grid.h(st), h1 = grid.h(st + 1), rho = h0 / h1, c1 = mid[i] * h1;
      stepRun[i].push_back(mat(rho, (mid[i] * h0 - c1) / h1));
      stepIn[i].push_back(mat(rho, (pieces[i].hi * h0 - c1) / h1));
      stepOut[i].push_back(mat(rho, (pieces[i].lo * h0 - c1) / h1));
    }
  // The scale h_{k−1}^(−q) of the bins entering (and leaving) at step k ≥ 1, the same for every row.
  std::vector<double> binScales(std::max<std::size_t>(kCount, 1) * kMaxMoments, 0.0);
  for (std::size_t k = 1; k < kCount; ++k) {
    double* sc = binScales.data() + (k - 1) * kMaxMoments;
    const double ih = 1.0 / grid.h(k - 1);
    sc[0] = 1.0;
    for (std::size_t q = 1; q < static_cast<std::size_t>(P); ++q) sc[q] = sc[q - 1] * ih;
  }
#pragma omp parallel
  {
    Buffers& mine = buffers[static_cast<std::size_t>(omp_get_thread_num())];
#pragma omp for schedule(dynamic, 16)
    for (std::size_t row = 0; row < nRows; ++row) {
      if (poll.stop()) continue;
      const std::size_t j = rows != nullptr ? (*rows)[row] : row;
      const auto je = static_cast<Eigen::Index>(j);
      // In chunks of kChunk distances, so that the distance buffers stay in the first-level cache beside the
      // histograms.
      for (std::vector<MomentsOf<P>>& c : mine.copies) std::fill(c.begin(), c.end(), MomentsOf<P>{});
      for (std::size_t from = 0; from < n; from += kChunk) {
        const std::size_t len = std::min(kChunk, n - from);
        detail::distancesTo(px[je], py[je], pz[je], px.data() + from, py.data() + from, pz.data() + from, len,
                            mine.d2buf.data(), mine.rbuf.data());
        for (std::size_t f = 0; f < fam.phi.size(); ++f) {
          detail::binGuesses(mine.d2buf.data(), len, 1.0 / upper[f][0], halfM, mine.guess.data());
          binMomentsOf(paddedMoments(P) / 4, mine.d2buf.data(), mine.rbuf.data(), mine.guess.data(),
                       massd != nullptr ? massd + from : nullptr, mass[0], len, upper[f].data(), lowerEdge[f].data(),
                       nbi, mine.copies[f].data()->s.data());
        }
      }
      for (std::size_t f = 0; f < fam.phi.size(); ++f)
        mergeCopies(mine.copies[f].data()->s.data(), nBounds + 1, paddedMoments(P), mine.hist[f].data()->s.data());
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
        const double centre = mid[i] * grid.h(0);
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
        {  // in units of h_0
          const double ih = 1.0 / grid.h(0);
          double scale = 1.0;
          for (std::size_t p = 0; p < static_cast<std::size_t>(P); ++p) run.s[p] *= scale, scale *= ih;
        }
        Slide sl;
        sl.kCount = kCount;
        sl.steps = stepRun[i].size();
        sl.run = stepRun[i].data(), sl.in = stepIn[i].data(), sl.out = stepOut[i].data();
        sl.scale = binScales.data();
        // [hi h_{k−1}, hi h_k) enters, [lo h_{k−1}, lo h_k) leaves, one bin further per step
        sl.enter = hiHist[binAt(hi, 1) - 1].s.data();
        sl.leave = lo.zero ? nullptr : mine.hist[lo.family][binAt(lo, 1) - 1].s.data();  // the grid has ≥ 2 values
        sl.stride = paddedMoments(P);
        sl.cf = cf[i].data(), sl.cg = cg[i].data();
        sl.start = run.s.data();
        sl.first = i == 0;
        sl.F = mine.F.data(), sl.G = mine.G.data();
        slide(static_cast<std::size_t>(P), sl);
      }
      for (std::size_t k = 0; k < kCount; ++k) {
        const double ih = 1.0 / grid.h(k);
        mine.rho[k] = mine.F[k] * ih * ih * ih * norm;  // eq. (4)
        t.slope[t.layout.index(k, row)] = -mine.G[k] / mine.F[k];
      }
      detail::logOf(mine.rho.data(), mine.lnRho.data(), kCount);
      for (std::size_t k = 0; k < kCount; ++k) t.lnRho[t.layout.index(k, row)] = mine.lnRho[k];
      for (std::size_t k = kCount; k < t.layout.blocks() * kSweepBlock; ++k)
        t.lnRho[t.layout.index(k, row)] = t.slope[t.layout.index(k, row)] = 0.0;
    }
  }
  poll.finish();
  return t;
}

}  // namespace

DensityTable buildDensityTable(const ParticleSet& particles, const HGrid& grid, KernelKind kernel,
                               const WorkControl& control, const IdList* rows) {
  if (kernel == KernelKind::M4) return detail::buildDensityTableM4(particles, grid, control, rows);
  const std::vector<KernelPiece> pieces = kernelPieces(kernel, true);
  std::size_t degree = 0;
  for (const KernelPiece& p : pieces) degree = std::max(degree, p.c.size());
  const double norm = kernelConstants(kernel).norm;
  if (degree <= 6) return buildWithMoments<6>(particles, grid, pieces, norm, control, rows);
  if (degree <= 9) return buildWithMoments<9>(particles, grid, pieces, norm, control, rows);
  if (degree <= static_cast<std::size_t>(kMaxMoments))
    return buildWithMoments<kMaxMoments>(particles, grid, pieces, norm, control, rows);
  throw std::logic_error("kernel degree above the density table's moments");
}

}  // namespace sphx
