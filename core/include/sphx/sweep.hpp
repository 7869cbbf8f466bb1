#pragma once
// The paper's study (Sect. 3.1): the error of the SPH ∇P/ρ at a probe as a function of one h shared by
// all particles, over a log grid of h, and the h that minimises E_r and E_mod.
//
// The stages, each reusable when only later parameters change:
//   geometry  — the h grid and each probe's neighbours sorted by distance (particles, probes, grid size)
//   densities — ln ρ_j(h_k) and d ln ρ_j/d ln h at every grid value for every particle (no γ)
//   pressure  — P_j/ρ_j² = K ρ_j^(γ−2) at every grid value for every particle (γ)
//   curves    — E_r, E_mod, E_dir, cos Θ and N_n on the grid (γ, the exact field), from below the first
//               neighbour until E_r provably cannot fall lower (the tail bound, README "The global optimum")
//   optima    — the global minimum of E_r and every crossing |a| = |e|, each refined between grid values
#include <array>
#include <cstdint>
#include <limits>
#include <functional>
#include <string>
#include <vector>

#include "sphx/cancel.hpp"
#include "sphx/eos.hpp"
#include "sphx/errors.hpp"
#include "sphx/estimators.hpp"
#include "sphx/huge_pages.hpp"
#include "sphx/kernel.hpp"
#include "sphx/plummer.hpp"
#include "sphx/types.hpp"

namespace sphx {

// h_k = h_0 2^(k/m), k = 0 … size−1, with h_{k+m} = 2 h_k exactly: the support 2h_k of a grid value is
// itself a grid boundary, which lets ρ(h) at every grid value come from one histogram per particle.
class HGrid {
 public:
  HGrid() = default;
  // h0 > 0, perOctave ≥ 1, mainSize ≥ 2, totalSize ≥ mainSize.
  HGrid(double h0, int perOctave, std::size_t mainSize, std::size_t totalSize);

  std::size_t size() const noexcept { return m_totalSize; }      // the grid with its extension
  std::size_t mainSize() const noexcept { return m_mainSize; }   // the requested --h-values
  int perOctave() const noexcept { return m_perOctave; }
  double h(std::size_t k) const noexcept { return m_bound[k]; }
  // Boundaries h_b for b = 0 … size + perOctave − 1 (the supports of every grid value) and their squares.
  const std::vector<double>& bounds() const noexcept { return m_bound; }
  const std::vector<double>& bounds2() const noexcept { return m_bound2; }
  // The k with h_k ≤ h < h_{k+1} (k + 1 < size), or npos outside [h_0, h_{size−1}).
  std::size_t cellOf(double h) const noexcept;
  static constexpr std::size_t npos = std::numeric_limits<std::size_t>::max();

 private:
  double m_h0 = 0.0;
  int m_perOctave = 1;
  std::size_t m_mainSize = 0;
  std::size_t m_totalSize = 0;
  std::vector<double> m_bound, m_bound2;
};

// A probe's neighbours, nearest first: every other particle (the lists depend on no kernel and no grid;
// only `inside` does). In a share of the particles (sweep_shared.hpp) only the share's own, nearest first.
struct ProbeNeighbourhood {
  ParticleId id = 0;
  ParticleId row = 0;                // the probe's own row in the density and pressure tables (= id in one process)
  std::vector<ParticleId> j;         // the other particles (their table rows), by increasing distance
  std::vector<double> d2;            // |x_i − x_j|²
  std::vector<double> r;             // |x_i − x_j|
  // m_j (x_i − x_j)/r by component (0 for coincident particles), the vector weight of each term of eq. (3)
  std::vector<double> mux, muy, muz;
  std::vector<std::uint32_t> inside;  // inside[k]: neighbours with r < ζh_k, the kernel's support (N_n at h_k)
  std::vector<double> lnR;            // ln r, for the tail bound's powers of r
};

struct SweepGeometry {
  HGrid grid;
  KernelKind kernel = KernelKind::M4;  // the support ζ that `inside` counts within, and every later stage's kernel
  std::vector<ProbeNeighbourhood> probes;
  ParticleId base = 0;  // the particle id of table row 0: the neighbour in row j is particle base + j
};

// The grid runs log-spaced from just below the first neighbour of any probe (no neighbour: E_r = 1) to the
// largest h that gives a probe 50 % of N (both within the kernel's support ζh), in `hValues` values, then on at the same spacing until every
// particle lies inside the support of every probe (the extension where optima at very large h are found;
// the curves stop earlier, where the tail bound proves that E_r cannot fall lower). Every probe keeps all
// the other particles. Throws for N < 3 or hValues < 2.
// `control` (here and below) is polled per iteration; when it says cancel the function throws Cancelled.
//
// planSweepGrid finds the grid alone, in O(N) memory (what a cost estimate needs before anything large
// is allocated); buildSweepGeometry(…, grid) then sorts each probe's neighbourhood.
HGrid planSweepGrid(const ParticleSet& particles, const IdList& probes, std::size_t hValues, KernelKind kernel,
                    const WorkControl& control = {});
SweepGeometry buildSweepGeometry(const ParticleSet& particles, const IdList& probes, const HGrid& grid,
                                 KernelKind kernel, const WorkControl& control = {});
SweepGeometry buildSweepGeometry(const ParticleSet& particles, const IdList& probes, std::size_t hValues,
                                 KernelKind kernel, const WorkControl& control = {});
// The same neighbourhoods on another grid or for another kernel: only the counts `inside` are redone
// (O(P·(N + K))), no distance is computed or sorted again.
SweepGeometry recountSweepGeometry(SweepGeometry geometry, const HGrid& grid, KernelKind kernel);

// Grid values are handled in blocks of kSweepBlock (one 8-lane vector of doubles). A table over
// (grid value k, particle j) stores each block of grid values as its own slab, particle after particle:
// index(k, j) = ((k / 8)·n + j)·8 + k mod 8. One particle's 8 values of a block are one cache line, and
// the slab a block's sums read (8 values × N) is a contiguous 640 KB at N = 10⁴, cached while every
// probe reads it.
inline constexpr std::size_t kSweepBlock = 8;
struct SweepTableLayout {
  std::size_t n = 0;  // particles
  std::size_t k = 0;  // grid values
  std::size_t blocks() const noexcept { return (k + kSweepBlock - 1) / kSweepBlock; }
  std::size_t size() const noexcept { return blocks() * n * kSweepBlock; }
  std::size_t index(std::size_t kk, std::size_t j) const noexcept {
    return ((kk / kSweepBlock) * n + j) * kSweepBlock + kk % kSweepBlock;
  }
};

// ln ρ_j(h_k) (eq. (4), self term included) and its slope d ln ρ/d ln h, exact at every grid value.
// Lanes past the last grid value hold 0 and are never read.
struct DensityTable {
  SweepTableLayout layout;
  HugeVector<double> lnRho;
  HugeVector<double> slope;
  double lnRhoAt(std::size_t kk, std::size_t j) const noexcept { return lnRho[layout.index(kk, j)]; }
  double slopeAt(std::size_t kk, std::size_t j) const noexcept { return slope[layout.index(kk, j)]; }
};
DensityTable buildDensityTable(const ParticleSet& particles, const HGrid& grid, const WorkControl& control = {});
// The same for any kernel (kernel.hpp): the moments Σ m r^p its pieces need, binned on every piece edge
// β h_k (sweep_density_kernels.cpp); M4 is the function above. With `rows`, only the rows of those
// particles (row i: particle rows[i]), each summed over every particle as in the whole table.
DensityTable buildDensityTable(const ParticleSet& particles, const HGrid& grid, KernelKind kernel,
                               const WorkControl& control = {}, const IdList* rows = nullptr);

// A = P/ρ² = K ρ_j(h_k)^(γ−2) at every (k, j), laid out like DensityTable.
struct PressureTable {
  SweepTableLayout layout;
  HugeVector<double> a;
  // The grid values [0, filled) hold P/ρ² (a multiple of kSweepBlock, or layout.k): all of them in a table
  // built whole; a table built in part is extended by extendPressureTable, and nothing reads past `filled`.
  std::size_t filled = 0;
  double at(std::size_t k, std::size_t j) const noexcept { return a[layout.index(k, j)]; }
};
PressureTable buildPressureTable(const DensityTable& rho, const Polytrope& eos, const WorkControl& control = {});
// The same in the memory of `spare` (a table no longer needed, e.g. the last γ's), so a change of γ does not
// fault in and zero a new table (40 MB at N = 10⁴ with 499 h values), for the grid values below `upTo`
// (rounded up to a block; all by default): a Study computes the rest only when something reads it (the
// curves of fig. 3 end about half way along the grid).
PressureTable buildPressureTable(const DensityTable& rho, const Polytrope& eos, const WorkControl& control,
                                 PressureTable&& spare, std::size_t upTo = std::numeric_limits<std::size_t>::max());
// Computes the grid values [t.filled, upTo) of a table built in part from `rho` and `eos` (the same bits as
// the whole table: every entry goes through the same vector exp). Not to be called inside a parallel region.
void extendPressureTable(PressureTable& t, const DensityTable& rho, const Polytrope& eos, std::size_t upTo,
                         const WorkControl& control = {});

// Optimum flags, beside the ErrorFlag bits of the errors at the optimum.
inline constexpr std::uint32_t kOptimumAtLowEdge = 1U << 8U;   // the minimum is the smallest grid value
inline constexpr std::uint32_t kOptimumAtHighEdge = 1U << 9U;  // the largest h evaluated
inline constexpr std::uint32_t kOptimumUndefined = 1U << 10U;  // undefined everywhere (a probe at the centre)
inline constexpr std::uint32_t kOptimumFewNeighbours = 1U << 11U;   // at most 2 neighbours at the optimum
inline constexpr std::uint32_t kOptimumAllInside = 1U << 12U;       // every other particle inside the support
inline constexpr std::uint32_t kOptimumOutsideWindow = 1U << 13U;   // the global optimum lies outside the window
inline constexpr std::uint32_t kOptimumUnproven = 1U << 14U;  // the grid ended before the tail bound held
                                                              // (always for γ ≤ 1/3; else the farthest particles)

// "ok", or the optimum's flags and its error flags joined by '|' (low_edge, high_edge, undefined,
// few_neighbours, all_inside, outside_window, unproven, …).
std::string optimumFlagNames(std::uint32_t flags);

// A window of neighbour counts, in % of N: the optima are taken over the h whose N_n lies in [lo, hi] % of
// N. The default is the whole range.
struct NeighbourWindow {
  double lo = 0.0;
  double hi = 100.0;
  bool whole() const noexcept { return lo <= 0.0 && hi >= 100.0; }
  bool operator==(const NeighbourWindow&) const = default;
};
// The h interval [from, to] of a probe whose N_n lies in the window (to = ∞ for hi = 100 %): N_n(h) steps
// up by one where the support ζh passes each neighbour's distance.
struct HInterval {
  double from = 0.0, to = 0.0;
  bool contains(double h) const noexcept { return h >= from && h <= to; }
};
HInterval windowInterval(const SweepGeometry& g, std::size_t p, std::size_t n, const NeighbourWindow& w);
// "LO:HI" in % of N (decimals), 0 ≤ LO < HI ≤ 100; throws std::invalid_argument saying what is wrong.
NeighbourWindow parseNeighbourWindow(const std::string& text);
std::string windowText(const NeighbourWindow& w);  // "0:100"

// Which crossing |a| = |e| (E_mod = 0) is "the E_mod-optimal h" (README "The global optimum").
enum class ModulusChoice {
  NearestEr,  // the crossing nearest in ln h to the E_r optimum: the default
  LowestEr,   // the crossing with the lowest E_r (there E_r = E_dir)
  SmallestH,  // the first crossing
};

inline constexpr std::array<ModulusChoice, 3> kModulusChoices = {ModulusChoice::NearestEr, ModulusChoice::LowestEr,
                                                                ModulusChoice::SmallestH};
std::string modulusChoiceName(ModulusChoice c);   // "nearest-er", "lowest-er", "smallest-h"
std::string modulusChoiceWords(ModulusChoice c);  // "crossing |a| = |e| nearest the E_r optimum", …
// Throws std::invalid_argument listing the names.
ModulusChoice parseModulusChoice(const std::string& name);

struct OptimumOptions {
  NeighbourWindow window;
  ModulusChoice modulus = ModulusChoice::NearestEr;
  bool operator==(const OptimumOptions&) const = default;
};

struct ErrorCurve {
  std::size_t computed = 0;  // grid values evaluated: from h_0 until the tail bound holds
  bool proven = false;       // the tail bound holds at the last value: no h beyond has a lower E_r or E_mod
  double tailBound = 0.0;    // the bound on |a(h)| for every h beyond the last value (0 where unproven)
  std::vector<double> eR, eMod, eDir, cosTheta;
  std::vector<std::uint32_t> nNgb, flags;
  std::vector<Vec3> field;  // the SPH ∇P/ρ at each value
};

struct Optimum {
  double h = std::numeric_limits<double>::quiet_NaN();
  Vec3 field = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());  // the SPH ∇P/ρ at h
  ErrorTerms errors{};
  std::uint32_t nNgb = 0;
  std::uint32_t flags = 0;  // kOptimum… | the error flags at the optimum
};

struct ProbeCurves {
  Vec3 exact = Vec3::Zero();  // the exact ∇P/ρ at the probe
  ErrorCurve curve;
};

namespace detail {
class CellSource;
}

// One evaluation context: everything the field of a probe at any h needs.
struct SweepContext {
  const ParticleSet& particles;
  const SweepGeometry& geometry;
  const DensityTable& density;
  const PressureTable& pressure;
  Polytrope eos;
  // The field between grid values when the tables hold only a share of the particles (sweep_shared.cpp);
  // null: from `density` and `pressure`.
  detail::CellSource* cells = nullptr;
  // With a pressure table built in part: called with k (outside any parallel region) before the curves read
  // P/ρ² at grid values below k, to extend the table that far.
  const std::function<void(std::size_t)>* needPressure = nullptr;
};

// eq. (3) at probe p and grid value k, with ρ exact on the grid.
Vec3 sweepFieldOnGrid(const SweepContext& c, std::size_t p, std::size_t k);
// eq. (3) at probe p and any h inside the grid: between grid values P_j/ρ_j² = K ρ_j^(γ−2) is
// interpolated in ln h by cubic Hermite polynomials from its exact values and slopes (γ − 2)·A·d ln ρ/d ln h
// at the nodes (error bounded in the tests).
// NaN outside [h_0, h_{size−1}); std::logic_error where the pressure table is not yet filled.
Vec3 sweepFieldAt(const SweepContext& c, std::size_t p, double h);
// N_n: other particles within the support ζh of probe p.
std::uint32_t sweepNeighbours(const SweepGeometry& g, std::size_t p, double h);

// The curves of every probe, at least over the main grid and then on until the tail bound holds for the
// lowest E_r so far, globally and (if the window ends later) within the window.
std::vector<ProbeCurves> computeCurves(const SweepContext& c, const PlummerModel& model,
                                       const NeighbourWindow& window = {}, const WorkControl& control = {});
// The same against any exact field: exact[p] is the exact ∇P/ρ at probe p (a user's own profile).
// Throws std::invalid_argument unless there is one finite vector per probe.
std::vector<ProbeCurves> computeCurves(const SweepContext& c, const std::vector<Vec3>& exact,
                                       const NeighbourWindow& window = {}, const WorkControl& control = {});

// A crossing of |a(h)| = |e|: E_mod = 0 there and E_r = E_dir.
struct Crossing {
  double h = 0.0;
  std::uint32_t nNgb = 0;
  double eR = 0.0, eDir = 0.0;
};

struct ProbeOptima {
  Optimum byEr;    // min E_r, eq. (9), within the window
  Optimum byEmod;  // the chosen crossing (E_mod = 0, eq. (11)) within the window, else min E_mod there
  Optimum globalEr, globalEmod;  // the same over every h > 0 (equal to the above for the whole window)
  std::vector<Crossing> crossings;  // every crossing, by increasing h
};
// The global minimum of E_r over the evaluated range (which the tail bound extends to every h > 0): every
// cell whose nodes or whose model between them could hold a lower value is refined by Brent's method, and
// where a probe has few neighbours every interval between events (a neighbour entering the support or
// crossing h) is sampled. E_r to better than 1e-6 relative in h. Crossings by bracketing roots.
std::vector<ProbeOptima> findOptima(const SweepContext& c, const std::vector<ProbeCurves>& curves,
                                    const OptimumOptions& options = {}, const WorkControl& control = {});

// The double-kernel estimate at probe p: the modulus of eq. (3) at hMod, the direction at hDir.
struct DoubleKernelEstimate {
  double hMod = 0.0;
  double hDir = 0.0;
  Vec3 field = Vec3::Zero();
  ErrorTerms errors{};
  std::uint32_t nNgbMod = 0;
  std::uint32_t nNgbDir = 0;
};
DoubleKernelEstimate doubleKernelAt(const SweepContext& c, std::size_t p, const Vec3& exact, double hMod,
                                    double hDir);

}  // namespace sphx
