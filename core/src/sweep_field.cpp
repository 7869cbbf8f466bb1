// The γ-dependent stages of the sweep: P/ρ², the field on and between grid values, curves and optima.
#include <algorithm>
#include <boost/math/tools/minima.hpp>
#include <boost/math/tools/roots.hpp>
#include <cmath>
#include <limits>
#include <numbers>
#include <tuple>

#include "sphx/sweep.hpp"
#include "vector_math.hpp"

namespace sphx {

namespace {
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
// Brent's tolerance is 2^(1−bits) relative to h/h_k ≈ 1; converged to about 2.5× that: 6e-4 < 1e-3.
constexpr int kBrentBits = 13;
// The extension goes on until both minima lie this many grid values behind the last one evaluated.
constexpr std::size_t kInteriorMargin = 3;
}  // namespace

std::string optimumFlagNames(std::uint32_t flags) {
  std::string s;
  for (const auto& [bit, name] : {std::pair{kOptimumAtLowEdge, "low_edge"}, std::pair{kOptimumAtHighEdge, "high_edge"},
                                  std::pair{kOptimumUndefined, "undefined"}})
    if ((flags & bit) != 0U) s.append(s.empty() ? "" : "|").append(name);
  const std::uint32_t errors = flags & 0xffU;
  if (errors != 0U) s.append(s.empty() ? "" : "|").append(errorFlagNames(errors));
  return s.empty() ? "ok" : s;
}

PressureTable buildPressureTable(const DensityTable& rho, const Polytrope& eos) {
  PressureTable t;
  t.layout = rho.layout;
  t.a.resize(t.layout.size());  // every entry is written below
  const std::size_t size = t.layout.size();
  const std::size_t chunk = t.layout.n * kSweepBlock;  // one slab
#pragma omp parallel for schedule(static)
  for (std::size_t from = 0; from < size; from += chunk)
    detail::scaledExp(&rho.lnRho[from], &t.a[from], std::min(chunk, size - from), eos.gamma - 2.0, eos.K);  // P/ρ² = K ρ^(γ−2)
  return t;
}

namespace {

// One vector of kSweepBlock doubles: GCC lowers it to one AVX-512, two AVX2 or four SSE2 registers.
using Block = double __attribute__((vector_size(kSweepBlock * sizeof(double))));

// eq. (3)'s sum Σ_q (A_i + A_j) f'(r_q/h) m_j u_q at the kSweepBlock grid values k0 … k0 + 7 at once, one
// lane per grid value, over the neighbours q < end of a probe. Each lane adds its terms in the order of
// q, exactly as a scalar loop would; a term counts where r_q < 2h_k (d² < support2) and takes the inner
// piece of f' where r_q < h_k (d² < core2), the same tests that define N_n and the pieces.
// `slab` is the block's slab of A = P/ρ² (k0 a multiple of kSweepBlock). Built for AVX-512, AVX2 and baseline x86-64.
__attribute__((target_clones("avx512f", "avx2", "default"))) void pressureBlock(
    const ProbeNeighbourhood& nb, std::size_t end, const double* slab,
    const Block& ai, const Block& ih, const Block& support2, const Block& core2, Block out[3]) {
  Block sx = {}, sy = {}, sz = {};
  const Block zero = {};
  for (std::size_t q = 0; q < end; ++q) {
    Block aj;
    __builtin_memcpy(&aj, slab + static_cast<std::size_t>(nb.j[q]) * kSweepBlock, sizeof aj);
    const double d2 = nb.d2[q];
    const Block v = nb.r[q] * ih;
    const Block t = 2.0 - v;
    const Block fp = d2 < core2 ? v * (-3.0 + 2.25 * v) : -0.75 * t * t;
    const Block w = d2 < support2 ? (ai + aj) * fp : zero;
    sx += w * nb.mux[q];
    sy += w * nb.muy[q];
    sz += w * nb.muz[q];
  }
  out[0] = sx;
  out[1] = sy;
  out[2] = sz;
}

// The fields of probe p at the grid values k0 + l for the lanes l in [lo, hi) of the block that starts
// at k0 (a multiple of kSweepBlock); field[l] for those lanes.
void fieldsOnGridBlock(const SweepContext& c, std::size_t p, std::size_t k0, std::size_t lo, std::size_t hi,
                       Vec3* field) {
  const ProbeNeighbourhood& nb = c.geometry.probes[p];
  const HGrid& grid = c.geometry.grid;
  const auto m = static_cast<std::size_t>(grid.perOctave());
  Block ai, ih, support2, core2;
  for (std::size_t l = 0; l < kSweepBlock; ++l) {
    const bool used = l >= lo && l < hi;
    const std::size_t k = used ? k0 + l : k0 + lo;
    ai[l] = used ? c.pressure.at(k, nb.id) : 0.0;
    ih[l] = 1.0 / grid.h(k);
    support2[l] = used ? grid.bounds2()[k + m] : -1.0;  // (2h_k)²; an unused lane takes no term
    core2[l] = grid.bounds2()[k];
  }
  Block s[3];
  const double* slab = c.pressure.a.data() + c.pressure.layout.index(k0, 0);
  pressureBlock(nb, nb.inside[k0 + hi - 1], slab, ai, ih, support2, core2, s);
  for (std::size_t l = lo; l < hi; ++l) {
    const double i = ih[l];
    field[l] = (std::numbers::inv_pi * i * i * i * i) * Vec3(s[0][l], s[1][l], s[2][l]);  // ∂W/∂r = f'(v)/(π h⁴)
  }
}

}  // namespace

Vec3 sweepFieldOnGrid(const SweepContext& c, std::size_t p, std::size_t k) {
  Vec3 f[kSweepBlock];
  const std::size_t lane = k % kSweepBlock;
  fieldsOnGridBlock(c, p, k - lane, lane, lane + 1, f);
  return f[lane];
}

std::uint32_t sweepNeighbours(const SweepGeometry& g, std::size_t p, double h) {
  const ProbeNeighbourhood& nb = g.probes[p];
  const double s2 = (2.0 * h) * (2.0 * h);
  return static_cast<std::uint32_t>(std::lower_bound(nb.d2.begin(), nb.d2.end(), s2) - nb.d2.begin());
}

namespace {

// A = K ρ^(γ−2) over one grid cell [h_k, h_{k+1}) of a probe, for the probe and its `count` nearest
// neighbours: the node values and the products value × d ln ρ/d ln h at both ends, four contiguous
// doubles each, so that many evaluations inside one cell (Brent's) stream them instead of gathering.
struct CellTerms {
  std::size_t k = HGrid::npos;
  double self[4] = {};
  std::vector<double> terms;  // 4 per neighbour, nearest first
};

void fillCellTerms(const SweepContext& c, std::size_t p, std::size_t k, std::size_t count, CellTerms& out) {
  const ProbeNeighbourhood& nb = c.geometry.probes[p];
  const SweepTableLayout& layout = c.pressure.layout;
  const double* a = c.pressure.a.data();
  const double* s = c.density.slope.data();
  const auto put = [&](std::size_t j, double* at) {
    const std::size_t i0 = layout.index(k, j), i1 = layout.index(k + 1, j);
    at[0] = a[i0];
    at[1] = a[i0] * s[i0];
    at[2] = a[i1];
    at[3] = a[i1] * s[i1];
  };
  out.k = k;
  put(nb.id, out.self);
  out.terms.resize(4 * count);
  for (std::size_t q = 0; q < count; ++q) put(nb.j[q], &out.terms[4 * q]);
}

// eq. (3) at h inside the cell of `cell`: A by cubic Hermite in t = ln h over [ln h_k, ln h_{k+1}], of
// width Δ = ln 2 / m, from its node values and its slopes (γ − 2)·A·d ln ρ/d ln h.
Vec3 fieldInCell(const SweepContext& c, std::size_t p, const CellTerms& cell, double h) {
  const HGrid& grid = c.geometry.grid;
  const ProbeNeighbourhood& nb = c.geometry.probes[p];
  const double delta = std::numbers::ln2 / grid.perOctave();
  const double t = std::log(h / grid.h(cell.k)) / delta;
  const double t2 = t * t, t3 = t2 * t;
  const double e = c.eos.gamma - 2.0;
  const double w00 = 2 * t3 - 3 * t2 + 1, w10 = (t3 - 2 * t2 + t) * delta * e, w01 = -2 * t3 + 3 * t2,
               w11 = (t3 - t2) * delta * e;
  const auto pOverRho2 = [&](const double* u) { return w00 * u[0] + w10 * u[1] + w01 * u[2] + w11 * u[3]; };
  const double ih = 1.0 / h;
  const double scale = std::numbers::inv_pi * ih * ih * ih * ih;
  const double ai = pOverRho2(cell.self);
  const std::uint32_t inside = sweepNeighbours(c.geometry, p, h);
  const double* u = cell.terms.data();
  double sx = 0.0, sy = 0.0, sz = 0.0;
  for (std::uint32_t q = 0; q < inside; ++q) {
    const double v = nb.r[q] * ih;
    const double fp = v < 1.0 ? v * (-3.0 + 2.25 * v) : -0.75 * (2.0 - v) * (2.0 - v);
    const double w = (ai + pOverRho2(u + 4 * static_cast<std::size_t>(q))) * fp;
    sx += w * nb.mux[q];
    sy += w * nb.muy[q];
    sz += w * nb.muz[q];
  }
  return scale * Vec3(sx, sy, sz);
}

// sweepFieldAt for many h of one probe: the terms of the last two cells visited are kept.
class ProbeFieldAt {
 public:
  ProbeFieldAt(const SweepContext& c, std::size_t p) : m_c(c), m_p(p) {}
  Vec3 operator()(double h) {
    const std::size_t k = m_c.geometry.grid.cellOf(h);
    if (k == HGrid::npos) return Vec3::Constant(kNan);
    CellTerms* cell = m_cells[0].k == k ? &m_cells[0] : m_cells[1].k == k ? &m_cells[1] : nullptr;
    if (cell == nullptr) {
      cell = &m_cells[m_next];
      m_next ^= 1U;
      fillCellTerms(m_c, m_p, k, m_c.geometry.probes[m_p].inside[k + 1], *cell);
    }
    return fieldInCell(m_c, m_p, *cell, h);
  }

 private:
  const SweepContext& m_c;
  std::size_t m_p;
  CellTerms m_cells[2];
  unsigned m_next = 0;
};

}  // namespace

Vec3 sweepFieldAt(const SweepContext& c, std::size_t p, double h) {
  const std::size_t k = c.geometry.grid.cellOf(h);
  if (k == HGrid::npos) return Vec3::Constant(kNan);
  CellTerms cell;
  fillCellTerms(c, p, k, sweepNeighbours(c.geometry, p, h), cell);
  return fieldInCell(c, p, cell, h);
}

std::vector<ProbeCurves> computeCurves(const SweepContext& c, const PlummerModel& model, const CancelCheck& cancelled) {
  CancelPoll poll(cancelled);
  const std::size_t probes = c.geometry.probes.size();
  const std::size_t total = c.geometry.grid.size();
  std::vector<ProbeCurves> out(probes);
  std::vector<std::size_t> bestR(probes, 0), bestM(probes, 0);
  std::vector<char> done(probes, 0);
#pragma omp parallel
  {
#pragma omp for schedule(static)
    for (std::size_t p = 0; p < probes; ++p) {
      out[p].exact = exactPressureField(model, c.eos, c.particles.positions().col(c.geometry.probes[p].id));
      for (auto* v : {&out[p].curve.eR, &out[p].curve.eMod, &out[p].curve.eDir, &out[p].curve.cosTheta}) v->reserve(total);
    }
    // Block by block, every probe in turn: a block's slab of P/ρ² stays in cache while all probes read it.
    // A probe stops once past the main grid with both minima kInteriorMargin values behind it. Each
    // probe stays on one thread (round robin), so no block waits for the others: a probe's state is
    // its own.
    for (std::size_t k0 = 0; k0 < total; k0 += kSweepBlock) {
      const std::size_t count = std::min(kSweepBlock, total - k0);
#pragma omp for schedule(static, 1) nowait
      for (std::size_t p = 0; p < probes; ++p) {
        if (done[p] != 0 || poll.stop()) continue;
        Vec3 fields[kSweepBlock];
        fieldsOnGridBlock(c, p, k0, 0, count, fields);
        ErrorCurve& cv = out[p].curve;
        for (std::size_t l = 0; l < count; ++l) {
          const std::size_t k = k0 + l;
          if (k >= c.geometry.grid.mainSize() && k >= bestR[p] + kInteriorMargin && k >= bestM[p] + kInteriorMargin) {
            done[p] = 1;
            break;
          }
          const ErrorTerms t = decomposeError(out[p].exact, fields[l]);
          cv.eR.push_back(t.eR);
          cv.eMod.push_back(t.eMod);
          cv.eDir.push_back(t.eDir);
          cv.cosTheta.push_back(t.cosTheta);
          cv.nNgb.push_back(c.geometry.probes[p].inside[k]);
          cv.flags.push_back(t.flags);
          // NaN compares false: an undefined value never becomes the best.
          if (!(cv.eR[bestR[p]] <= t.eR) && !std::isnan(t.eR)) bestR[p] = k;
          if (!(cv.eMod[bestM[p]] <= t.eMod) && !std::isnan(t.eMod)) bestM[p] = k;
          cv.computed = k + 1;
        }
      }
    }
  }
  poll.finish();
  return out;
}

namespace {

// `fieldAt` evaluates probe p between grid values; both optima of a probe share it, and with it the
// cell terms when their grid minima lie in the same cells.
Optimum refine(const SweepContext& c, std::size_t p, ProbeFieldAt& fieldAt, const ProbeCurves& pc,
               const std::vector<double>& values, double ErrorTerms::*objective) {
  Optimum o;
  const std::size_t n = pc.curve.computed;
  std::size_t best = n;
  for (std::size_t k = 0; k < n; ++k)
    if (!std::isnan(values[k]) && (best == n || values[k] < values[best])) best = k;
  if (best == n) {  // nothing defined anywhere: the errors and h stay NaN, and the flags say why
    o.errors = ErrorTerms{kNan, kNan, kNan, kNan, pc.exact.norm() == 0.0 ? kExactZero : kNonFinite};
    o.flags = kOptimumUndefined | o.errors.flags;
    return o;
  }
  const HGrid& grid = c.geometry.grid;
  double h = grid.h(best);
  if (best == 0) o.flags |= kOptimumAtLowEdge;
  if (best + 1 == n && n == grid.size()) o.flags |= kOptimumAtHighEdge;
  if (best > 0 && best + 1 < grid.size()) {
    const double h0 = grid.h(best);
    const double lo = grid.h(best - 1) / h0;
    // The upper end stays a hair inside the last grid cell, where interpolation is defined.
    const double hi = std::min(grid.h(best + 1), std::nextafter(grid.h(grid.size() - 1), 0.0)) / h0;
    bool found = false;
    if (objective == &ErrorTerms::eMod && pc.exact.norm() > 0.0) {
      // E_mod = |σ| with σ(h) = (|e| − |a(h)|)/|e|: where σ changes sign the minimum is its root, a kink
      // that Brent's parabolas approach slowly; a bracketing root finder gets it in a few steps.
      const double ne = pc.exact.norm();
      const auto sigma = [&](double s) { return (ne - fieldAt(s * h0).norm()) / ne; };
      const double sLo = sigma(lo), sMid = (ne - sweepFieldOnGrid(c, p, best).norm()) / ne, sHi = sigma(hi);
      for (const auto& [a, b, fa, fb] : {std::tuple{lo, 1.0, sLo, sMid}, std::tuple{1.0, hi, sMid, sHi}}) {
        if (found || !(fa * fb < 0.0)) continue;
        std::uintmax_t iterations = 50;
        const auto [r0, r1] = boost::math::tools::toms748_solve(
            sigma, a, b, fa, fb, boost::math::tools::eps_tolerance<double>(kBrentBits + 4), iterations);
        const double root = std::fabs(sigma(r0)) <= std::fabs(sigma(r1)) ? r0 : r1;
        if (std::fabs(sigma(root)) < values[best]) h = root * h0;
        found = true;
      }
    }
    if (!found) {
      const auto f = [&](double s) {
        const double v = decomposeError(pc.exact, fieldAt(s * h0)).*objective;
        return std::isnan(v) ? std::numeric_limits<double>::infinity() : v;
      };
      const auto [s, value] = boost::math::tools::brent_find_minima(f, lo, hi, kBrentBits);
      if (value < values[best]) h = s * h0;
    }
  }
  o.h = h;
  o.errors = decomposeError(pc.exact, h == grid.h(best) ? sweepFieldOnGrid(c, p, best) : fieldAt(h));
  o.nNgb = sweepNeighbours(c.geometry, p, h);
  o.flags |= o.errors.flags;
  return o;
}

}  // namespace

std::vector<ProbeOptima> findOptima(const SweepContext& c, const std::vector<ProbeCurves>& curves,
                                    const CancelCheck& cancelled) {
  CancelPoll poll(cancelled);
  std::vector<ProbeOptima> out(curves.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t p = 0; p < curves.size(); ++p) {
    if (poll.stop()) continue;
    ProbeFieldAt fieldAt(c, p);  // many evaluations in the cells around the grid minima
    out[p].byEr = refine(c, p, fieldAt, curves[p], curves[p].curve.eR, &ErrorTerms::eR);
    out[p].byEmod = refine(c, p, fieldAt, curves[p], curves[p].curve.eMod, &ErrorTerms::eMod);
  }
  poll.finish();
  return out;
}

DoubleKernelEstimate doubleKernelAt(const SweepContext& c, std::size_t p, const Vec3& exact, double hMod,
                                    double hDir) {
  DoubleKernelEstimate d;
  d.hMod = hMod;
  d.hDir = hDir;
  d.field = combineDoubleKernel(sweepFieldAt(c, p, hMod), sweepFieldAt(c, p, hDir));
  d.errors = decomposeError(exact, d.field);
  d.nNgbMod = sweepNeighbours(c.geometry, p, hMod);
  d.nNgbDir = sweepNeighbours(c.geometry, p, hDir);
  return d;
}

}  // namespace sphx
