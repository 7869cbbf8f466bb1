#pragma once
// A study is a small cache of stages (ARCHITECTURE.md, "Data flow"): each keeps its result with the
// parameters it depends on, and a change recomputes only what lies downstream of it.
//   particles(N, r_c, seed) → probes(r_c, spec) → geometry(h-values) → densities → pressure(γ)
//   → curves(r_c, γ, window) → optima(window, E_mod choice) → double kernel(k, modulus rule)
// Moving γ re-samples nothing, searches no neighbours and recomputes no density; moving k redoes no
// optimum search. The total mass M and K are exact rescalings (Rescaling): every stage computes at
// M = 1, K = 1, and the results are handed out multiplied by their factor, so moving M or K reruns no
// stage (with a user's exact field the curves and what follows rerun: that field need not scale).
// The stage counters say what ran, for tests and for the GUI's status bar.
#include <functional>
#include <memory>
#include <optional>
#include <variant>
#include <vector>

#include "sphx/cancel.hpp"
#include "sphx/cost.hpp"
#include "sphx/kernel.hpp"
#include "sphx/probes.hpp"
#include "sphx/sweep.hpp"

namespace sphx {

class Collective;   // sweep_shared.hpp
struct SharedSweep;

struct ModulusFromEmod {  // h_mod is the E_mod-optimal h of each probe (the paper's Sect. 3.1)
  bool operator==(const ModulusFromEmod&) const = default;
};
struct ModulusFromCount {  // h_mod gives each probe this many neighbours (the paper's 10 % recipe)
  std::size_t neighbours = 1000;
  bool operator==(const ModulusFromCount&) const = default;
};
struct ModulusFromEta {  // h_mod is each probe's h of the η rule, h = η (m/ρ)^{1/3} (smoothing.hpp)
  double eta = 1.2;
  bool operator==(const ModulusFromEta&) const = default;
};
using ModulusRule = std::variant<ModulusFromEmod, ModulusFromCount, ModulusFromEta>;

struct StudyParams {
  std::size_t n = 10000;
  double rc = 0.25;
  std::uint64_t seed = 1;
  double mass = 1.0;
  double gamma = 5.0 / 3.0;
  double K = 1.0;
  // The smoothing kernel (kernel.hpp). Changing it re-plans the grid and recounts each probe's neighbours
  // on it, and recomputes the densities and all that follows; it re-samples nothing and sorts no
  // neighbourhood again.
  KernelKind kernel = KernelKind::M4;
  ProbeSpec probes = ShellProbes{};
  std::size_t hValues = 200;
  double ratio = 2.0;  // k = h_dir / h_mod
  // h_mod = modulusScale × the modulus rule's h (the explorer's h/h_opt for the fixed-count and η rules).
  double modulusScale = 1.0;
  ModulusRule modulus = ModulusFromEmod{};
  OptimumOptions optimum;  // the window of neighbour counts and which crossing is the E_mod optimum
};

struct StageCounts {
  // geometry counts every (re)count of N_n on the grid; neighbourhoods only the sorts of each probe's
  // distances, which a new grid or kernel for the same probes does not redo.
  int particles = 0, probes = 0, grid = 0, neighbourhoods = 0, geometry = 0, densities = 0, pressure = 0, curves = 0,
      optima = 0,
      doubleKernel = 0;
};

// A study's results at another r_c, total mass M or K, without recomputing them (README "Scaling").
// At a fixed N and seed the sample scales with r_c (eq. (13): x ∝ r_c), so with s = r_c'/r_c,
// μ = M'/M and κ = K'/K every length (h, r) scales by s, every density by μ/s³, and the exact and the
// SPH ∇P/ρ alike by κ μ^(γ−1) s^(2−3γ) (eqs. (3), (4) and (12): ρ^(γ−2) ∇ρ and Σ m ρ^(γ−2) ∇W scale
// the same way); E_r, E_mod, E_dir, cos Θ and N_n do not change.
struct Rescaling {
  double length = 1.0, mass = 1.0, K = 1.0, gamma = 5.0 / 3.0;
  bool identity() const noexcept { return length == 1.0 && mass == 1.0 && K == 1.0; }
  double field() const noexcept;    // the factor of ∇P/ρ
  double density() const noexcept;  // μ / s³
};
void rescale(Optimum& o, const Rescaling& s) noexcept;
void rescale(std::vector<ProbeCurves>& curves, const Rescaling& s);
void rescale(std::vector<ProbeOptima>& optima, const Rescaling& s);
void rescale(std::vector<DoubleKernelEstimate>& estimates, const Rescaling& s);

class Study {
 public:
  explicit Study(StudyParams params = {});
  ~Study();
  Study(const Study&) = delete;
  Study& operator=(const Study&) = delete;

  // Nothing is computed here; the next accessor recomputes what the change invalidated.
  // Throws std::invalid_argument for values out of range (N < 3, r_c, M, γ, K, k ≤ 0, hValues < 2).
  // A change of M or K alone recomputes nothing (see the file's comment).
  void setParams(const StudyParams& params);
  const StudyParams& params() const noexcept { return m_params; }
  // Study these particles instead of a sample (params().n and seed are then not used).
  void setParticles(Positions positions);
  // The same without a copy: positions kept alive elsewhere (SharedPositions::borrow).
  void setParticles(SharedPositions positions);
  // The exact ∇P/ρ at points `at` (one per column) for an equation of state: the field E_r is measured
  // against. By default the Plummer sphere's (exactPressureField of model()); a user's own profile here.
  using ExactField = std::function<std::vector<Vec3>(const Positions& at, const Polytrope& eos)>;
  // Replaces the exact field (an empty function restores Plummer's); the curves and what follows rerun,
  // and so they do for every later change of M or K: the function is called with the actual (γ, K).
  void setExactField(ExactField exact);

  // Takes `from`'s sample (the same positions, shared, not copied) and probes, and joins the studies that
  // share its probes' sorted neighbourhoods: one copy of them, held by one study at a time and moved to
  // the study whose geometry() needs them, which recounts N_n on its own grid and kernel
  // (recountSweepGeometry, O(P·(N + K)); counted as a geometry stage) but samples and sorts nothing. A
  // study's stages stay cached while its neighbourhoods are away; if the study holding them is destroyed,
  // the next one to need them sorts them again. Stages this study holds for the same sample are kept.
  // Studies that share a sample must be used from one thread. Throws std::invalid_argument (and changes
  // nothing) unless both sample alike (N, r_c, seed, probe spec; neither with setParticles).
  void shareSample(Study& from);
  // Whether this study holds the sorted neighbourhoods of its probes, or can take them from a study it
  // shares its sample with.
  bool hasNeighbourhoods() const noexcept;

  const PlummerModel& model() const noexcept;  // r_c and M
  // The particles with their masses M/N (the positions are those the stages read).
  const ParticleSet& particles();
  const ProbeSet& probes();
  // The h grid, planned in O(N) memory before any neighbourhood is kept (planSweepGrid).
  const HGrid& grid();
  // The sweep's cost through the optima, from the planned grid, on omp_get_max_threads() threads.
  SweepCost cost();
  // The cost of what optima() (curves() when throughOptima is false) would compute now: stages that are
  // cached count nothing, stages that replace a value count no memory. sampleStagesCounted: an earlier
  // estimate already counts this study's neighbourhoods and densities (so they are not counted again).
  SweepCost pendingCost(bool throughOptima = true, bool sampleStagesCounted = false);
  // The stages' own tables, at the unit normalisation M = 1, K = 1 whatever params() say: the geometry's
  // m_j (x_i − x_j)/r with m_j = 1/N, ln ρ of unit mass, P/ρ² = ρ^(γ−2). (ρ scales by M, P/ρ² by K M^(γ−2).)
  const SweepGeometry& geometry();
  const DensityTable& densities();
  const PressureTable& pressure();
  // At the current M and K: ∇P/ρ (exact and SPH) and the tail bound by Rescaling{1, M, K, γ}.field()
  // from the unit-normalisation stages; where that factor is 1 the stage's value itself, else a rescaled
  // copy kept until the stage or the factor changes.
  const std::vector<ProbeCurves>& curves();
  const std::vector<ProbeOptima>& optima();
  const std::vector<DoubleKernelEstimate>& doubleKernel();
  // eq. (3) at probe p for any h inside the grid (sweepFieldAt), at M and K; NaN outside it. Caches nothing.
  Vec3 fieldAt(std::size_t p, double h);

  const StageCounts& counts() const noexcept { return m_counts; }
  // Polled by the long stages (geometry, densities, pressure, curves, optima): when it says cancel the
  // running stage throws Cancelled and keeps nothing, and the stages before it stay cached; its
  // progress sink hears each stage's name and fraction.
  void setControl(WorkControl control) { m_control = std::move(control); }
  void setCancelCheck(CancelCheck check) { m_control.cancelled = std::move(check); }
  // Asked before the geometry stage allocates: when the sweep's estimated peak (cost()) exceeds the
  // limit, the stage throws MemoryRefused and nothing large is allocated. None by default.
  void setMemoryLimit(std::function<MemoryLimit()> limit) { m_memoryLimit = std::move(limit); }
  // Spread the curves and optima over the ranks of `comm` (sweep_shared.hpp; not owned, null: one process).
  // Every rank's study must have the same parameters and sample. curves() and optima() are then the shared
  // sweep's (the same bits on any number of ranks); geometry(), densities(), pressure() and what reads them
  // would hold the whole sample and are for one process.
  void setShare(Collective* comm);
  // With a share: the shared sweep (at M = 1, K = 1), with this rank's stage times and holdings.
  const SharedSweep& sharedRun() { return unitShared(); }

 private:
  struct Stages;
  struct Baton;  // which of the studies sharing a sample holds its sorted neighbourhoods
  // Takes the shared neighbourhoods from the study that holds them, if they are for these probes.
  void takeNeighbourhoods(const HGrid& grid);
  // The stages at M = 1, K = 1, and the factor that takes their ∇P/ρ to params().
  const ParticleSet& unitParticles();
  const std::vector<ProbeCurves>& unitCurves();
  const std::vector<ProbeOptima>& unitOptima();
  const SharedSweep& unitShared();
  std::vector<Vec3> unitExact();  // the exact field at the probes, at M = 1 and K = 1
  SweepContext context();
  const PressureTable& partialPressure();  // the pressure stage, filled as far as it has been read
  Rescaling normalisation() const noexcept;
  StudyParams m_params;
  StageCounts m_counts;
  WorkControl m_control;
  std::function<MemoryLimit()> m_memoryLimit;
  Collective* m_share = nullptr;
  std::unique_ptr<Stages> m_stages;
};

}  // namespace sphx
