#pragma once
// The sweep's field between grid values, shared by the curves (sweep_field.cpp) and the optimum search
// (sweep_optima.cpp). Private to the core.
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include "sphx/sweep.hpp"

namespace sphx::detail {

// |x_i − x_j|² for the particles j in [from, to), j ≠ i, in particle order.
void distancesInRange(const PositionsView& x, ParticleId i, ParticleId from, ParticleId to, std::vector<double>& d2);
// The neighbourhood of particle i among the particles [from, to) (i excluded), nearest first with ties by
// id, its counts `inside` on the grid for the support ζ; with `full` also the vector weights and ln r (else
// only d², r and the ids). `d2` is scratch.
void sortedNeighbourhood(const ParticleSet& particles, ParticleId i, ParticleId from, ParticleId to, const HGrid& grid,
                         double zeta, bool full, std::vector<double>& d2, ProbeNeighbourhood& nb);

// windowInterval of a probe with `others` neighbours, rAt(q) the distance of its q-th nearest (0-based).
HInterval windowIntervalOf(std::size_t others, std::size_t n, double zeta, const NeighbourWindow& w,
                           const std::function<double(std::size_t)>& rAt);

// buildDensityTable for M4 (sweep_density.cpp), of every particle or of `rows` only.
DensityTable buildDensityTableM4(const ParticleSet& particles, const HGrid& grid, const WorkControl& control,
                                 const IdList* rows);

// A = K ρ^(γ−2) over one grid cell [h_k, h_{k+1}) of a probe, for the probe and its `count` nearest
// neighbours: the node values and the products value × d ln ρ/d ln h at both ends, one array each
// (nearest first), so that many evaluations inside one cell (Brent's) stream them instead of gathering.
struct CellTerms {
  std::size_t k = HGrid::npos;
  double self[4] = {};
  std::vector<double> a0, as0, a1, as1;  // A and A·d ln ρ/d ln h at h_k and at h_{k+1}
};

void fillCellTerms(const SweepContext& c, std::size_t p, std::size_t k, std::size_t count, CellTerms& out);
// The field between grid values when the tables hold a share of the particles (sweep_shared.cpp): every
// rank calls it with the same h, for the one probe the context's geometry holds.
class CellSource {
 public:
  virtual ~CellSource() = default;
  virtual Vec3 fieldAt(double h) = 0;
};

// The fields of probe p at the grid values k0 + l, l in [lo, hi) of the block from k0 (a multiple of
// kSweepBlock): field[l], summed over p's neighbourhood in its order.
void fieldsOnGrid(const SweepContext& c, std::size_t p, std::size_t k0, std::size_t lo, std::size_t hi, Vec3* field);

// eq. (3) at h inside the cell of `cell`: A by cubic Hermite in t = ln h over [ln h_k, ln h_{k+1}], of
// width Δ = ln 2 / m, from its node values and its slopes (γ − 2)·A·d ln ρ/d ln h.
Vec3 fieldInCell(const SweepContext& c, std::size_t p, const CellTerms& cell, double h);

// sweepFieldAt for many h of one probe: the terms of the last two cells visited are kept, in storage that
// outlives the probe (a thread reuses it for its next probe, so the arrays are not allocated again).
class ProbeFieldAt {
 public:
  ProbeFieldAt(const SweepContext& c, std::size_t p, CellTerms (&cells)[2]) : m_c(c), m_p(p), m_cells(cells) {
    m_cells[0].k = m_cells[1].k = HGrid::npos;
  }
  Vec3 operator()(double h) {
    const std::size_t k = m_c.geometry.grid.cellOf(h);
    if (k == HGrid::npos) return Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    if (m_c.cells != nullptr) return m_c.cells->fieldAt(h);
    CellTerms* cell = m_cells[0].k == k ? &m_cells[0] : m_cells[1].k == k ? &m_cells[1] : nullptr;
    if (cell == nullptr) {
      cell = &m_cells[m_next];
      fillCellTerms(m_c, m_p, k, m_c.geometry.probes[m_p].inside[k + 1], *cell);
    }
    m_next = cell == &m_cells[0] ? 1U : 0U;  // the other slot is the least recently used
    return fieldInCell(m_c, m_p, *cell, h);
  }

 private:
  const SweepContext& m_c;
  std::size_t m_p;
  CellTerms (&m_cells)[2];
  unsigned m_next = 0;
};

// The tail bound (sweep_tail.cpp; README "The global optimum"), for a kernel of support ζ and
// W = σ f(r/h)/h³. For every h ≥ H:
//  - h³ ρ_j(h) = σ Σ_l m_l f(r_jl/h) never decreases, since f falls with r/h. So for γ < 2,
//    A_j(h) = K ρ_j^(γ−2) ≤ A_j(H) (h/H)^(6−3γ); for γ ≥ 2, f ≤ f(0) gives ρ_j ≤ σ f(0) M/h³ and
//    A_j(h) ≤ K (σ f(0) M/h³)^(γ−2).
//  - Each term of eq. (3) is then at most c_j h^(2−3γ) φ(r_j/h) = c_j r_j^(2−3γ) ψ(r_j/h), with φ = |f'|,
//    ψ(v) = v^(3γ−2) φ(v) and c_j = m_j (A_i(H) + A_j(H)) H^(3γ−6) σ (γ < 2) or 2 m_j K (σ f(0) M)^(γ−2) σ.
//  - For γ > 1/3, ψ → 0 at v → 0 and vanishes from v = ζ; it rises to one maximum at v* and then falls.
//    Over h ≥ H, v ≤ r/H, so the term is at most c_j r^(2−3γ) ψ(min(r/H, v*)) =: B_j.
//  - Term j points along −(x_i − x_j) at every h (f' ≤ 0, every factor before it positive), so along any
//    axis w its share of a(h)·w keeps one sign: a(h)·w ≤ S⁺_w = Σ_j B_j max(û_j·w, 0) and
//    a(h)·w ≥ −S⁻_w = −Σ_j B_j max(−û_j·w, 0), û_j = (x_i − x_j)/r_j (both signs kept, so the bound needs
//    no sign convention). For three orthonormal axes, |a|² = Σ_w (a·w)² ≤ Σ_w max(S⁺_w, S⁻_w)².
// So |a(h)| ≤ U(H) = (Σ_w max(S⁺_w, S⁻_w)²)^½ for every h ≥ H, and there E_r ≥ E_mod ≥ 1 − U/|e|. With the
// first axis along e, the sums see the cancellation of opposite neighbours that Σ_j B_j (never smaller,
// by Minkowski) ignores: at N = 10⁴ the curves stop 12 % (Wendland C2) to 22 % (Wendland C4) sooner in pair terms.
struct TailShape {
  bool usable = false;               // γ > 1/3
  double vStar = 0.0, psiMax = 0.0;  // v* and ψ(v*)
};
TailShape tailShape(KernelKind kernel, double gamma);
// The sums of probe p at h_k from which S⁺_w and S⁻_w follow, over the neighbours its context holds (additive
// over the chunks of a shared sweep), for the axis `along` (unit) and two orthogonal to it; powR[q] =
// r_q^(2−3γ); totalMass M.
struct TailSums {
  // Σ_j B_j |û_j·w| and Σ_j B_j û_j·w of each axis in turn (S± = (first ± second)/2)
  double s[6] = {};
};
TailSums tailSumsAt(const SweepContext& c, std::size_t p, std::size_t k, const TailShape& t, const double* powR,
                    double totalMass, const Vec3& along);
// U = (Σ_w max(S⁺_w, S⁻_w)²)^½.
double tailBound(const TailSums& s);

// How the curves' sums are taken: in one process over each probe's whole neighbourhood (computeCurves);
// in a share of the particles per chunk, exchanged among the ranks (sweep_shared.cpp). Every call is made
// by every rank with the same arguments.
class CurveSums {
 public:
  virtual ~CurveSums() = default;
  // N_n of probe p at grid value k (of the whole sample), and its interval of a neighbour window.
  virtual std::uint32_t count(std::size_t p, std::size_t k) const = 0;
  virtual HInterval window(std::size_t p, const NeighbourWindow& w) const = 0;
  // One block of the curves: the fields of `probes` at the grid values k0 … k0 + width − 1, then
  // record(i, field) for each, which says whether probe i's tail bound is due at grid value k0 + width − 1 and
  // with which first axis (unit), then settle(i, U) for those due. One process (WholeSums) does each probe's
  // three steps at once, in one loop over the probes (a probe's steps read only its own sums); a shared
  // sweep (SharedSums) in three collective steps over all of them.
  using Record = std::function<bool(std::size_t i, const Vec3* field, Vec3& along)>;
  using Settle = std::function<void(std::size_t i, double u)>;
  virtual void block(const std::vector<std::size_t>& probes, std::size_t k0, std::size_t width, const TailShape& t,
                     const Record& record, const Settle& settle, CancelPoll& poll) = 0;
};
// computeCurves with the sums of `sums`; c gives the grid, the kernel, the probes' count and γ.
std::vector<ProbeCurves> computeCurvesWith(const SweepContext& c, const std::vector<Vec3>& exact,
                                           const NeighbourWindow& window, const WorkControl& control,
                                           CurveSums& sums);

}  // namespace sphx::detail
