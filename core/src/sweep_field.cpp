// The γ-dependent stages of the sweep: P/ρ², the field on and between grid values, and the curves with
// their tail bound. The optimum search is in sweep_optima.cpp.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "sphx/kernel.hpp"
#include "sphx/sweep.hpp"
#include "sweep_internal.hpp"
#include "sweep_slopes.hpp"
#include "vector_math.hpp"

#include <omp.h>

namespace sphx {

namespace {
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
}  // namespace

std::string optimumFlagNames(std::uint32_t flags) {
  std::string s;
  for (const auto& [bit, name] :
       {std::pair{kOptimumAtLowEdge, "low_edge"}, std::pair{kOptimumAtHighEdge, "high_edge"},
        std::pair{kOptimumUndefined, "undefined"}, std::pair{kOptimumFewNeighbours, "few_neighbours"},
        std::pair{kOptimumAllInside, "all_inside"}, std::pair{kOptimumOutsideWindow, "outside_window"},
        std::pair{kOptimumUnproven, "unproven"}})
    if ((flags & bit) != 0U) s.append(s.empty() ? "" : "|").append(name);
  const std::uint32_t errors = flags & 0xffU;
  if (errors != 0U) s.append(s.empty() ? "" : "|").append(errorFlagNames(errors));
  return s.empty() ? "ok" : s;
}

PressureTable buildPressureTable(const DensityTable& rho, const Polytrope& eos, const WorkControl& control) {
  return buildPressureTable(rho, eos, control, PressureTable{});
}

PressureTable buildPressureTable(const DensityTable& rho, const Polytrope& eos, const WorkControl& control,
                                 PressureTable&& spare, std::size_t upTo) {
  PressureTable t = std::move(spare);
  t.layout = rho.layout;
  t.a.resize(t.layout.size());  // every entry below `filled` is written
  t.filled = 0;
  extendPressureTable(t, rho, eos, upTo, control);
  return t;
}

void extendPressureTable(PressureTable& t, const DensityTable& rho, const Polytrope& eos, std::size_t upTo,
                         const WorkControl& control) {
  const std::size_t have = (t.filled + kSweepBlock - 1) / kSweepBlock;  // blocks of grid values held
  const std::size_t want = std::min(t.layout.blocks(), (std::min(upTo, t.layout.k) + kSweepBlock - 1) / kSweepBlock);
  if (want <= have) return;
  const std::size_t first = have * t.layout.n * kSweepBlock, last = want * t.layout.n * kSweepBlock;
  // Every element through the vector body of exp, none through a scalar remainder (whose last bits could
  // differ): each block's slab and each chunk is a multiple of 8 lanes, and the table is 64-byte aligned. So
  // an element's value does not depend on where it lies, which a share of the particles and a table
  // filled in parts rely on.
  constexpr std::size_t kChunk = std::size_t{1} << 16U;  // 512 KB of each table per iteration
  static_assert(kChunk % kSweepBlock == 0);
  CancelPoll poll(control, "pressure", (last - first + kChunk - 1) / kChunk);
#pragma omp parallel for schedule(static)
  for (std::size_t from = first; from < last; from += kChunk) {
    if (poll.stop()) continue;
    detail::scaledExp(&rho.lnRho[from], &t.a[from], std::min(kChunk, last - from), eos.gamma - 2.0, eos.K);  // P/ρ² = K ρ^(γ−2)
  }
  poll.finish();
  t.filled = std::min(t.layout.k, want * kSweepBlock);
}

namespace {

using detail::Block;
using detail::withSlope;

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

// eq. (3)'s sum Σ_q (A_i + A_j) f'(r_q/h) m_j u_q at the kSweepBlock grid values k0 … k0 + 7 at once, one
// lane per grid value, over the neighbours q < end of a probe. Each lane adds its terms in the order of
// q, exactly as a scalar loop would; a term counts where r_q < ζh_k (d² < support2), the test that
// defines N_n; M4 takes its inner piece where r_q < h_k (d² < core2).
// `slab` is the block's slab of A = P/ρ² (k0 a multiple of kSweepBlock). Built for AVX-512, AVX2 and baseline x86-64.
__attribute__((target_clones("avx512f", "avx2", "default"))) void pressureBlock(
    KernelKind kernel, const ProbeNeighbourhood& nb, std::size_t end, const double* slab,
    const Block& ai, const Block& ih, const Block& support2, const Block& core2, Block out[3]) {
  Block sx = {}, sy = {}, sz = {};
  const Block zero = {};
  withSlope(kernel, [&](auto slope) {
    for (std::size_t q = 0; q < end; ++q) {
      Block aj;
      __builtin_memcpy(&aj, slab + static_cast<std::size_t>(nb.j[q]) * kSweepBlock, sizeof aj);
      const double d2 = nb.d2[q];
      const Block v = nb.r[q] * ih;
      const Block fp = slope.fp(v, d2 < core2);
      const Block w = d2 < support2 ? (ai + aj) * fp : zero;
      sx += w * nb.mux[q];
      sy += w * nb.muy[q];
      sz += w * nb.muz[q];
    }
  });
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
  const KernelConstants kc = kernelConstants(c.geometry.kernel);
  Block ai, ih, support2, core2;
  for (std::size_t l = 0; l < kSweepBlock; ++l) {
    const bool used = l >= lo && l < hi;
    const std::size_t k = used ? k0 + l : k0 + lo;
    const double s = kc.support * grid.h(k);  // ζh_k, as the geometry's counts take it
    ai[l] = used ? c.pressure.at(k, nb.row) : 0.0;
    ih[l] = 1.0 / grid.h(k);
    support2[l] = used ? s * s : -1.0;  // an unused lane takes no term
    core2[l] = grid.bounds2()[k];
  }
  Block s[3];
  const double* slab = c.pressure.a.data() + c.pressure.layout.index(k0, 0);
  pressureBlock(c.geometry.kernel, nb, nb.inside[k0 + hi - 1], slab, ai, ih, support2, core2, s);
  for (std::size_t l = lo; l < hi; ++l) {
    const double i = ih[l];
    field[l] = (kc.norm * i * i * i * i) * Vec3(s[0][l], s[1][l], s[2][l]);  // ∂W/∂r = σ f'(v)/h⁴
  }
}

}  // namespace

Vec3 sweepFieldOnGrid(const SweepContext& c, std::size_t p, std::size_t k) {
  if (k >= c.pressure.filled)
    throw std::logic_error("P/rho^2 is not computed at grid value " + std::to_string(k) + " (the table holds " +
                           std::to_string(c.pressure.filled) + ")");
  Vec3 f[kSweepBlock];
  const std::size_t lane = k % kSweepBlock;
  fieldsOnGridBlock(c, p, k - lane, lane, lane + 1, f);
  return f[lane];
}

namespace {

// N_n = #{d² < (ζh)²} of a probe at h, found among its counts at the ends of h's cell k (h_k ≤ h < h_{k+1}:
// rounding is monotone, so inside[k] ≤ N_n ≤ inside[k+1]), or among all its distances where k is npos.
std::uint32_t neighboursAt(const SweepGeometry& g, std::size_t p, double h, std::size_t k) {
  const ProbeNeighbourhood& nb = g.probes[p];
  const double s = kernelConstants(g.kernel).support * h, s2 = s * s;
  const auto first = nb.d2.begin();
  const auto lo = k == HGrid::npos ? first : first + nb.inside[k];
  const auto hi = k == HGrid::npos ? nb.d2.end() : first + nb.inside[k + 1];
  return static_cast<std::uint32_t>(std::lower_bound(lo, hi, s2) - first);
}

}  // namespace

std::uint32_t sweepNeighbours(const SweepGeometry& g, std::size_t p, double h) {
  return neighboursAt(g, p, h, g.grid.cellOf(h));
}

namespace detail {

void fieldsOnGrid(const SweepContext& c, std::size_t p, std::size_t k0, std::size_t lo, std::size_t hi, Vec3* field) {
  fieldsOnGridBlock(c, p, k0, lo, hi, field);
}

void fillCellTerms(const SweepContext& c, std::size_t p, std::size_t k, std::size_t count, CellTerms& out) {
  const ProbeNeighbourhood& nb = c.geometry.probes[p];
  const SweepTableLayout& layout = c.pressure.layout;
  const double* a = c.pressure.a.data();
  const double* s = c.density.slope.data();
  out.k = k;
  {
    const std::size_t i0 = layout.index(k, nb.row), i1 = layout.index(k + 1, nb.row);
    out.self[0] = a[i0];
    out.self[1] = a[i0] * s[i0];
    out.self[2] = a[i1];
    out.self[3] = a[i1] * s[i1];
  }
  for (auto* v : {&out.a0, &out.as0, &out.a1, &out.as1}) v->resize(count);
  for (std::size_t q = 0; q < count; ++q) {
    const std::size_t i0 = layout.index(k, nb.j[q]), i1 = layout.index(k + 1, nb.j[q]);
    out.a0[q] = a[i0];
    out.as0[q] = a[i0] * s[i0];
    out.a1[q] = a[i1];
    out.as1[q] = a[i1] * s[i1];
  }
}

namespace {

// Σ_q (A_i + A_q) f'(r_q/h) m_q u_q over q < count, A_q = w·(a0, as0, a1, as1)_q: lane l of one 8-lane
// vector adds the terms q ≡ l (mod 8) in the order of q, and the lanes are added in order at the end, so
// every ISA adds the same terms in the same order (the clones with FMA may fuse products, a last-bit
// difference). Built for AVX-512, AVX2 and baseline x86-64.
__attribute__((target_clones("avx512f", "avx2", "default"))) void cellSum(
    KernelKind kernel, const ProbeNeighbourhood& nb, const CellTerms& cell, std::size_t count, double ai,
    const double w[4], double ih, double out[3]) {
  Block sx = {}, sy = {}, sz = {};
  const Block zero = {};
  const std::size_t full = count - count % kSweepBlock;
  const double zeta = kernelConstants(kernel).support;
  withSlope(kernel, [&](auto slope) {
  Block r, a0, as0, a1, as1, mx, my, mz;
  for (std::size_t q = 0; q < count; q += kSweepBlock) {
    if (q < full) {
      __builtin_memcpy(&r, &nb.r[q], sizeof r);
      __builtin_memcpy(&a0, &cell.a0[q], sizeof a0);
      __builtin_memcpy(&as0, &cell.as0[q], sizeof as0);
      __builtin_memcpy(&a1, &cell.a1[q], sizeof a1);
      __builtin_memcpy(&as1, &cell.as1[q], sizeof as1);
      __builtin_memcpy(&mx, &nb.mux[q], sizeof mx);
      __builtin_memcpy(&my, &nb.muy[q], sizeof my);
      __builtin_memcpy(&mz, &nb.muz[q], sizeof mz);
    } else {  // the last terms; the unused lanes lie outside every support (f' = 0)
      for (std::size_t l = 0; l < kSweepBlock; ++l) {
        const bool used = q + l < count;
        r[l] = used ? nb.r[q + l] : 2.0 * zeta / ih;
        a0[l] = used ? cell.a0[q + l] : 0.0;
        as0[l] = used ? cell.as0[q + l] : 0.0;
        a1[l] = used ? cell.a1[q + l] : 0.0;
        as1[l] = used ? cell.as1[q + l] : 0.0;
        mx[l] = used ? nb.mux[q + l] : 0.0;
        my[l] = used ? nb.muy[q + l] : 0.0;
        mz[l] = used ? nb.muz[q + l] : 0.0;
      }
    }
    const Block v = r * ih;
    const Block fp = v < zeta ? slope.fp(v, v < 1.0) : zero;
    const Block wt = (ai + (w[0] * a0 + w[1] * as0 + w[2] * a1 + w[3] * as1)) * fp;
    sx += wt * mx;
    sy += wt * my;
    sz += wt * mz;
  }
  });
  out[0] = out[1] = out[2] = 0.0;
  for (std::size_t l = 0; l < kSweepBlock; ++l) {
    out[0] += sx[l];
    out[1] += sy[l];
    out[2] += sz[l];
  }
}

}  // namespace

#pragma GCC diagnostic pop

Vec3 fieldInCell(const SweepContext& c, std::size_t p, const CellTerms& cell, double h) {
  const HGrid& grid = c.geometry.grid;
  const double delta = std::numbers::ln2 / grid.perOctave();
  const double t = std::log(h / grid.h(cell.k)) / delta;
  const double t2 = t * t, t3 = t2 * t;
  const double e = c.eos.gamma - 2.0;
  const double w[4] = {2 * t3 - 3 * t2 + 1, (t3 - 2 * t2 + t) * delta * e, -2 * t3 + 3 * t2, (t3 - t2) * delta * e};
  const double ih = 1.0 / h;
  const double scale = kernelConstants(c.geometry.kernel).norm * ih * ih * ih * ih;
  const double ai = w[0] * cell.self[0] + w[1] * cell.self[1] + w[2] * cell.self[2] + w[3] * cell.self[3];
  double s[3];
  cellSum(c.geometry.kernel, c.geometry.probes[p], cell, neighboursAt(c.geometry, p, h, cell.k), ai, w, ih, s);
  return scale * Vec3(s[0], s[1], s[2]);
}

}  // namespace detail

using detail::CellTerms;
using detail::fieldInCell;
using detail::fillCellTerms;

Vec3 sweepFieldAt(const SweepContext& c, std::size_t p, double h) {
  const std::size_t k = c.geometry.grid.cellOf(h);
  if (k == HGrid::npos) return Vec3::Constant(kNan);
  if (c.cells != nullptr) return c.cells->fieldAt(h);
  if (k + 1 >= c.pressure.filled)
    throw std::logic_error("P/rho^2 is not computed at h = " + std::to_string(h) + " (grid value " +
                           std::to_string(k + 1) + "; the table holds " + std::to_string(c.pressure.filled) + ")");
  CellTerms cell;
  fillCellTerms(c, p, k, sweepNeighbours(c.geometry, p, h), cell);
  return fieldInCell(c, p, cell, h);
}


std::vector<ProbeCurves> computeCurves(const SweepContext& c, const PlummerModel& model, const NeighbourWindow& window,
                                       const WorkControl& control) {
  std::vector<Vec3> exact(c.geometry.probes.size());
  for (std::size_t p = 0; p < exact.size(); ++p)
    exact[p] = exactPressureField(model, c.eos, c.particles.positions().col(c.geometry.probes[p].id));
  return computeCurves(c, exact, window, control);
}

namespace detail {

namespace {

// One process: each probe's sums over its whole neighbourhood, in distance order.
class WholeSums final : public CurveSums {
 public:
  explicit WholeSums(const SweepContext& c) : m_c(c), m_powR(static_cast<std::size_t>(omp_get_max_threads())) {}
  std::uint32_t count(std::size_t p, std::size_t k) const override { return m_c.geometry.probes[p].inside[k]; }
  HInterval window(std::size_t p, const NeighbourWindow& w) const override {
    return windowInterval(m_c.geometry, p, m_c.particles.size(), w);
  }
  void block(const std::vector<std::size_t>& probes, std::size_t k0, std::size_t width, const TailShape& t,
             const Record& record, const Settle& settle, CancelPoll& poll) override {
    const double totalMass = m_c.particles.masses().sum();
#pragma omp parallel for schedule(dynamic, 1)
    for (std::size_t i = 0; i < probes.size(); ++i)
      poll.capture([&] {
        Vec3 field[kSweepBlock], along;
        fieldsOnGridBlock(m_c, probes[i], k0, 0, width, field);
        if (record(i, field, along)) settle(i, boundOf(probes[i], k0 + width - 1, t, totalMass, along));
      });
    poll.check();
  }

 private:
  double boundOf(std::size_t p, std::size_t k, const TailShape& t, double totalMass, const Vec3& along) {
    const ProbeNeighbourhood& nb = m_c.geometry.probes[p];
    std::vector<double>& powR = m_powR[static_cast<std::size_t>(omp_get_thread_num())];
    powR.resize(nb.lnR.size());
    scaledExp(nb.lnR.data(), powR.data(), powR.size(), 2.0 - 3.0 * m_c.eos.gamma, 1.0);
    return tailBound(tailSumsAt(m_c, p, k, t, powR.data(), totalMass, along));
  }

  const SweepContext& m_c;
  std::vector<std::vector<double>> m_powR;  // r^(2−3γ) of a probe's neighbours, per thread
};

}  // namespace

std::vector<ProbeCurves> computeCurvesWith(const SweepContext& c, const std::vector<Vec3>& exact,
                                           const NeighbourWindow& window, const WorkControl& control,
                                           CurveSums& sums) {
  const std::size_t probes = c.geometry.probes.size();
  if (exact.size() != probes)
    throw std::invalid_argument("the exact field needs one vector per probe (" + std::to_string(probes) + "), not " +
                                std::to_string(exact.size()));
  for (const Vec3& e : exact)
    if (!e.allFinite()) throw std::invalid_argument("the exact field must be finite at every probe");
  const std::size_t total = c.geometry.grid.size();
  const std::size_t blocks = (total + kSweepBlock - 1) / kSweepBlock;
  // One unit per probe and block; a probe whose curve ends counts its remaining blocks at once.
  CancelPoll poll(control, "curves", probes * blocks);
  const TailShape shape = tailShape(c.geometry.kernel, c.eos.gamma);
  std::vector<ProbeCurves> out(probes);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> bestR(probes, kInf), bestWindow(probes, kInf), nextCheck(probes, 0.0), target(probes, 0.0);
  std::vector<HInterval> win(probes);
  std::vector<char> done(probes, 0);
  for (std::size_t p = 0; p < probes; ++p) {
    out[p].exact = exact[p];
    win[p] = window.whole() ? HInterval{0.0, kInf} : sums.window(p, window);
    ErrorCurve& cv = out[p].curve;
    for (auto* v : {&cv.eR, &cv.eMod, &cv.eDir, &cv.cosTheta}) v->reserve(total);
    cv.nNgb.reserve(total);
    cv.flags.reserve(total);
    cv.field.reserve(total);
  }
  // Block by block, every probe still running: a block's slab of P/ρ² stays in cache while all probes read
  // it. First the fields, then each probe's errors and whether its tail bound is due, then the bounds due
  // (CurveSums::block). A probe stops once past the main grid where the tail bound holds.
  std::vector<std::size_t> active;
  // Probe active[i]'s share of a block: its errors at the block's grid values and whether its tail bound is
  // due (then its first axis, e/|e|), and what the bound says.
  std::size_t k0 = 0, width = 0;
  const CurveSums::Record record = [&](std::size_t i, const Vec3* field, Vec3& along) {
    const std::size_t p = active[i];
    ErrorCurve& cv = out[p].curve;
    const double ne = out[p].exact.norm();
    for (std::size_t l = 0; l < width; ++l) {
      const std::size_t k = k0 + l;
      const ErrorTerms t = decomposeError(out[p].exact, field[l]);
      cv.eR.push_back(t.eR);
      cv.eMod.push_back(t.eMod);
      cv.eDir.push_back(t.eDir);
      cv.cosTheta.push_back(t.cosTheta);
      cv.nNgb.push_back(sums.count(p, k));
      cv.flags.push_back(t.flags);
      cv.field.push_back(field[l]);
      cv.computed = k + 1;
      const double h = c.geometry.grid.h(k);
      if (t.eR < bestR[p]) bestR[p] = t.eR;  // NaN compares false
      if (t.eR < bestWindow[p] && win[p].contains(h)) bestWindow[p] = t.eR;
    }
    const double h = c.geometry.grid.h(cv.computed - 1);
    if (cv.computed < c.geometry.grid.mainSize()) return false;
    if (!(ne > 0.0)) {  // the centre: nothing is defined at any h
      done[p] = 1;
      return false;
    }
    // The last grid value is always checked; before it, a check waits for nextCheck.
    const bool last = cv.computed == total;
    if (!shape.usable || (h < nextCheck[p] && !last)) return false;
    // E_r (and E_mod ≤ E_r) beyond h stays above the lowest value so far where U ≤ (1 − E)|e|; within a
    // window that ends later (and that some h reaches), above the window's lowest value too.
    double goal = (1.0 - bestR[p]) * ne;
    if (h < win[p].to && win[p].from < kInf) goal = std::min(goal, (1.0 - bestWindow[p]) * ne);
    // U(h) ≥ |a(h)|: no bound is summed while |a| itself is above the target.
    if (!(goal > 0.0) || cv.field.back().norm() > goal) return false;
    target[p] = goal;
    along = out[p].exact.normalized();
    return true;
  };
  const CurveSums::Settle settle = [&](std::size_t i, double u) {
    const std::size_t p = active[i];
    if (u <= target[p] * (1.0 - 1e-12)) {
      done[p] = 1;
      out[p].curve.proven = true;
      out[p].curve.tailBound = u;
    } else {
      // U falls about as h^(1−3γ): look again half way (in ln h) to where it would hold.
      nextCheck[p] = c.geometry.grid.h(k0 + width - 1) * std::pow(u / target[p], 0.5 / (3.0 * c.eos.gamma - 1.0));
    }
  };
  for (k0 = 0; k0 < total; k0 += kSweepBlock) {
    width = std::min(kSweepBlock, total - k0);
    active.clear();
    for (std::size_t p = 0; p < probes; ++p)
      if (done[p] == 0) active.push_back(p);
    if (active.empty()) break;
    if (c.needPressure != nullptr) (*c.needPressure)(k0 + width);
    sums.block(active, k0, width, shape, record, settle, poll);
    for (const std::size_t p : active) poll.advance(done[p] != 0 ? blocks - k0 / kSweepBlock : 1);
  }
  poll.finish();
  return out;
}

}  // namespace detail

std::vector<ProbeCurves> computeCurves(const SweepContext& c, const std::vector<Vec3>& exact,
                                       const NeighbourWindow& window, const WorkControl& control) {
  detail::WholeSums sums(c);
  return detail::computeCurvesWith(c, exact, window, control, sums);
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
