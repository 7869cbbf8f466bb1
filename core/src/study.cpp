#include "sphx/study.hpp"
#include "sphx/sweep_shared.hpp"

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <tuple>

#include <omp.h>

#include "sphx/sampler.hpp"

namespace sphx {

namespace {

// One cached stage: its value, the key it was computed for, and a generation that downstream keys use.
template <class Key, class Value>
struct Stage {
  std::optional<Key> key;
  std::optional<Value> value;
  std::uint64_t generation = 0;

  template <class Compute>
  const Value& get(const Key& k, int& counter, Compute&& compute) {
    return getReusing(k, counter, [&](std::optional<Value>&&) { return compute(); });
  }
  // get() whose compute is handed the stale value (moved out, or empty) to build in its memory.
  template <class Compute>
  const Value& getReusing(const Key& k, int& counter, Compute&& compute) {
    if (!key || !(*key == k)) {
      key.reset();  // a compute that throws (Cancelled) leaves the stage empty, never stale
      std::optional<Value> stale = std::move(value);
      value.reset();
      value.emplace(compute(std::move(stale)));
      key = k;
      ++generation;
      ++counter;
    }
    return *value;
  }
  bool fresh(const Key& k) const { return key && *key == k; }
};

// A stage's value at the study's M and K (Study::curves()): the value itself where the factor of ∇P/ρ is
// 1, else a copy rescaled by it, kept in `copy` while the stage's generation and the factor stay. `fix`
// finishes the copy (the user's exact field, which is not rescaled).
template <class Value, class Fix>
const Value& atNormalisation(const Value& unit, std::uint64_t generation, const Rescaling& scale,
                             Stage<std::tuple<std::uint64_t, double>, Value>& copy, int& copies, Fix&& fix) {
  const double f = scale.field();
  if (f == 1.0) return unit;
  return copy.get(std::make_tuple(generation, f), copies, [&] {
    Value v = unit;
    rescale(v, scale);
    fix(v);
    return v;
  });
}
template <class Value>
const Value& atNormalisation(const Value& unit, std::uint64_t generation, const Rescaling& scale,
                             Stage<std::tuple<std::uint64_t, double>, Value>& copy, int& copies) {
  return atNormalisation(unit, generation, scale, copy, copies, [](Value&) {});
}

void requirePositive(double v, const char* what) {
  if (!(v > 0.0) || !std::isfinite(v)) throw std::invalid_argument(std::string(what) + " must be a finite number > 0");
}

}  // namespace

// Every stage holds its value at M = 1, K = 1 (Study::normalisation() takes it to params()).
struct Study::Stages {
  // With shareSample: the studies of one sample and probes pass one set of sorted neighbourhoods
  // around. While another holds them this study's geometry stage keeps its key with no value.
  std::shared_ptr<Baton> baton;
  std::optional<SharedPositions> external;
  std::uint64_t externalGeneration = 0;
  ExactField exact;
  std::uint64_t exactGeneration = 0;
  std::vector<Vec3> userExact;  // the user's field at the probes for the curves held (unit: userExact / factor)
  PlummerModel model{0.25};     // at r_c and M, what model() gives
  PlummerModel unitModel{0.25};  // at r_c and M = 1, the exact field the curves are measured against
  SharedPositions positions;    // the particles stage's, shared by the set at M
  Stage<std::tuple<std::size_t, double, std::uint64_t, std::uint64_t>, ParticleSet> particles;
  Stage<std::tuple<std::uint64_t, double, ProbeSpec>, ProbeSet> probes;
  Stage<std::tuple<std::uint64_t, std::size_t, KernelKind>, HGrid> grid;
  Stage<std::uint64_t, SweepGeometry> geometry;
  std::uint64_t neighbourhoodsFor = 0;  // the probes generation whose sorted neighbourhoods the geometry holds
  Stage<std::uint64_t, DensityTable> densities;
  // Built over the main grid, which every curve covers; the curves, fieldAt and the double kernel extend it
  // as far as they read (needPressure), pressure() to the end.
  Stage<std::tuple<std::uint64_t, double>, PressureTable> pressure;
  std::function<void(std::size_t)> needPressure;
  // A user's exact field need not scale with M and K: then they are in the key (else 0).
  Stage<std::tuple<std::uint64_t, double, NeighbourWindow, std::uint64_t, double, double>, std::vector<ProbeCurves>> curves;
  Stage<std::tuple<std::uint64_t, OptimumOptions>, std::vector<ProbeOptima>> optima;
  // Spread over ranks (Study::setShare): the curves and optima at once, keyed by the grid, γ and the
  // curves' other keys.
  Stage<std::tuple<std::uint64_t, double, double, OptimumOptions, std::uint64_t, double, double>, SharedSweep> shared;
  Stage<std::tuple<std::uint64_t, double, ModulusRule, double>, std::vector<DoubleKernelEstimate>> doubleKernel;

  // What the accessors hand out at M and K: rescaled copies, not stages (nothing is recomputed).
  int copies = 0;
  Stage<std::tuple<std::uint64_t, double>, ParticleSet> particlesAtMass;
  Stage<std::tuple<std::uint64_t, double>, std::vector<ProbeCurves>> curvesAt;
  Stage<std::tuple<std::uint64_t, double>, std::vector<ProbeOptima>> optimaAt;
  Stage<std::tuple<std::uint64_t, double>, std::vector<DoubleKernelEstimate>> doubleKernelAt;

  // The keys of the stages pendingCost() looks at ahead of computing them.
  auto pressureKey(const StudyParams& p) const { return std::make_tuple(densities.generation, p.gamma); }
  auto curvesKey(const StudyParams& p) const {
    const bool user = static_cast<bool>(exact);
    return std::make_tuple(pressure.generation, p.rc, p.optimum.window, exactGeneration, user ? p.mass : 0.0,
                           user ? p.K : 0.0);
  }
};

struct Study::Baton {
  Stages* holder = nullptr;
};

namespace {
// Whether `holder` holds sorted neighbourhoods that serve the probes of `s` (the same positions, the same ids).
template <class Stages>
bool servesProbes(const Stages& holder, const Stages& s) {
  return holder.geometry.value && holder.probes.value && holder.neighbourhoodsFor == holder.probes.generation &&
         s.probes.value && holder.positions.data() == s.positions.data() && holder.probes.value->ids == s.probes.value->ids;
}
}  // namespace

Study::Study(StudyParams params) : m_stages(std::make_unique<Stages>()) {
  // Called only after partialPressure(), which holds the table for the current γ.
  m_stages->needPressure = [this](std::size_t k) {
    Stages& s = *m_stages;
    // Cancellable, but silent: it runs inside the stage that reads the table (the curves report progress).
    extendPressureTable(*s.pressure.value, *s.densities.value, Polytrope{m_params.gamma, 1.0}, k,
                        WorkControl{m_control.cancelled, {}});
  };
  setParams(params);
}
Study::~Study() {
  if (m_stages->baton && m_stages->baton->holder == m_stages.get()) m_stages->baton->holder = nullptr;
}

void Study::setParams(const StudyParams& p) {
  requirePositive(p.rc, "r_c");
  requirePositive(p.mass, "the mass M");
  requirePositive(p.gamma, "gamma");
  requirePositive(p.K, "K");
  requirePositive(p.ratio, "the kernel ratio k");
  requirePositive(p.modulusScale, "the modulus scale h/h_opt");
  if (p.n < 3) throw std::invalid_argument("a study needs N >= 3");
  if (p.hValues < 2) throw std::invalid_argument("a study needs at least 2 values of h");
  if (!(p.optimum.window.lo >= 0.0 && p.optimum.window.lo < p.optimum.window.hi && p.optimum.window.hi <= 100.0))
    throw std::invalid_argument("the neighbour window must satisfy 0 <= LO < HI <= 100 (% of N)");
  if (const auto* c = std::get_if<ModulusFromCount>(&p.modulus); c != nullptr && c->neighbours == 0)
    throw std::invalid_argument("the modulus neighbour count must be >= 1");
  if (const auto* e = std::get_if<ModulusFromEta>(&p.modulus)) checkEtaRule(e->eta, p.n, p.kernel);
  m_params = p;
  m_stages->model = PlummerModel(p.rc, p.mass);
  m_stages->unitModel = PlummerModel(p.rc);
}

Rescaling Study::normalisation() const noexcept { return Rescaling{1.0, m_params.mass, m_params.K, m_params.gamma}; }

void Study::setParticles(Positions positions) { setParticles(SharedPositions::own(std::move(positions))); }

void Study::setParticles(SharedPositions positions) {
  m_stages->external = std::move(positions);
  ++m_stages->externalGeneration;
}

void Study::setExactField(ExactField exact) {
  m_stages->exact = std::move(exact);
  ++m_stages->exactGeneration;
}

const PlummerModel& Study::model() const noexcept { return m_stages->model; }

bool Study::hasNeighbourhoods() const noexcept {
  const Stages& s = *m_stages;
  if (servesProbes(s, s)) return true;
  return s.baton && s.baton->holder != nullptr && servesProbes(*s.baton->holder, s);
}

void Study::shareSample(Study& from) {
  if (&from == this) return;
  const StudyParams &a = m_params, &b = from.m_params;
  Stages &s = *m_stages, &f = *from.m_stages;
  if (s.external || f.external || a.n != b.n || a.rc != b.rc || a.seed != b.seed || !(a.probes == b.probes))
    throw std::invalid_argument("a study shares only the sample of a study with the same N, r_c, seed and probes");
  const ProbeSet& probes = from.probes();  // samples and selects there, if it has not yet
  const auto sampleKey = *f.particles.key;  // = this study's key for its own parameters
  if (!s.particles.fresh(sampleKey)) {
    s.particles.key.reset();
    s.particles.value.reset();
    s.particles.value.emplace(ParticleSet::equalMass(f.positions, 1.0));  // an O(N) vector of masses
    s.positions = f.positions;
    s.particles.key = sampleKey;
    ++s.particles.generation;
  }
  const auto probesKey = std::make_tuple(s.particles.generation, a.rc, a.probes);
  if (!s.probes.fresh(probesKey)) {
    s.probes.key.reset();
    s.probes.value = probes;
    s.probes.key = probesKey;
    ++s.probes.generation;
  }
  if (!f.baton) {
    f.baton = std::make_shared<Baton>();
    if (servesProbes(f, f)) f.baton->holder = &f;
  }
  if (s.baton == f.baton) return;
  if (s.baton && s.baton->holder == &s) s.baton->holder = nullptr;  // it keeps its own, lent to no one
  s.baton = f.baton;
}

void Study::takeNeighbourhoods(const HGrid& grid) {
  Stages& s = *m_stages;
  if (s.geometry.value || !s.baton || s.baton->holder == nullptr || s.baton->holder == &s ||
      !servesProbes(*s.baton->holder, s))
    return;
  Stages& h = *s.baton->holder;
  s.geometry.value = std::move(h.geometry.value);
  h.geometry.value.reset();  // h keeps its key: its stages stay, and it takes these back when it needs them
  s.neighbourhoodsFor = s.probes.generation;
  s.baton->holder = &s;
  // Back where this study's stages were computed: `inside` again for its own grid and kernel, exactly as it
  // was, without a new generation (nothing downstream is stale). A stale stage is recounted by geometry().
  if (s.geometry.key && s.geometry.fresh(s.grid.generation)) {
    try {
      *s.geometry.value = recountSweepGeometry(std::move(*s.geometry.value), grid, m_params.kernel);
    } catch (...) {  // never a stale value under a fresh key
      s.geometry.key.reset();
      s.geometry.value.reset();
      throw;
    }
    ++m_counts.geometry;
  }
}

const ParticleSet& Study::unitParticles() {
  Stages& s = *m_stages;
  const bool ext = s.external.has_value();
  const auto key = std::make_tuple(ext ? 0 : m_params.n, ext ? 0.0 : m_params.rc, ext ? 0 : m_params.seed,
                                   s.externalGeneration);
  return s.particles.get(key, m_counts.particles, [&] {
    SharedPositions x = ext ? *s.external : SharedPositions::own(samplePlummer(s.unitModel, m_params.n, m_params.seed));
    ParticleSet unit = ParticleSet::equalMass(x, 1.0);
    s.positions = std::move(x);
    return unit;
  });
}

const ParticleSet& Study::particles() {
  const ParticleSet& unit = unitParticles();
  Stages& s = *m_stages;
  if (m_params.mass == 1.0) return unit;
  // The same positions (shared, not copied) with masses M/N: an O(N) vector, no resample.
  return s.particlesAtMass.get(std::make_tuple(s.particles.generation, m_params.mass), s.copies,
                               [&] { return ParticleSet::equalMass(s.positions, m_params.mass); });
}

const ProbeSet& Study::probes() {
  const ParticleSet& ps = unitParticles();
  return m_stages->probes.get(std::make_tuple(m_stages->particles.generation, m_params.rc, m_params.probes),
                              m_counts.probes,
                              [&] { return selectProbes(ps.positions(), m_params.rc, m_params.probes); });
}

const HGrid& Study::grid() {
  const ProbeSet& pr = probes();
  return m_stages->grid.get(std::make_tuple(m_stages->probes.generation, m_params.hValues, m_params.kernel),
                            m_counts.grid, [&] {
                              return planSweepGrid(unitParticles(), pr.ids, m_params.hValues, m_params.kernel,
                                                   m_control);
                            });
}

SweepCost Study::cost() {
  const HGrid& g = grid();
  return sweepCost(m_stages->particles.value->size(), m_stages->probes.value->ids.size(), g, omp_get_max_threads(),
                   m_params.kernel);
}

SweepCost Study::pendingCost(bool throughOptima, bool sampleStagesCounted) {
  SweepCost c = cost();
  const Stages& s = *m_stages;
  // A stage runs when its key differs from the one it holds, and so does every stage after it; it
  // allocates anew only where it holds nothing (a stage that runs again frees its value first).
  // Neighbourhoods lent to a study since destroyed are sorted again, and all that follows recomputed.
  const bool lost = !s.geometry.value && !hasNeighbourhoods();
  const bool fresh[] = {
      s.geometry.fresh(s.grid.generation) && !lost, s.densities.fresh(s.geometry.generation) && !lost,
      s.pressure.fresh(s.pressureKey(m_params)), s.curves.fresh(s.curvesKey(m_params)),
      s.optima.fresh(std::make_tuple(s.curves.generation, m_params.optimum))};
  const bool held[] = {s.geometry.value.has_value() || hasNeighbourhoods(), s.densities.value.has_value(),
                       s.pressure.value.has_value(), s.curves.value.has_value(), s.optima.value.has_value()};
  std::uint64_t added = 0;
  bool stale = sampleStagesCounted, sampleRuns = false;
  for (std::size_t i = 0; i < c.stages.size(); ++i) {
    StageCost& st = c.stages[i];
    stale = stale || !fresh[i];
    const bool runs = stale && !(sampleStagesCounted && i < 2) && (throughOptima || i + 1 < c.stages.size());
    sampleRuns = sampleRuns || (runs && i < 2);
    if (!runs) st.seconds = 0.0;
    if (!runs || held[i]) st.bytes = 0;
    added += st.bytes;
  }
  // The particles exist already; the transient is needed while the neighbourhoods or the densities run.
  c.particleBytes = 0;
  if (!sampleRuns) c.transientBytes = 0;
  c.peakBytes = added + c.transientBytes;
  return c;
}

const SweepGeometry& Study::geometry() {
  const HGrid& g = grid();
  Stages& s = *m_stages;
  takeNeighbourhoods(g);
  if (!s.geometry.value) s.geometry.key.reset();  // lent to a study since destroyed: sorted again below
  // Another grid or kernel for the same probes: their sorted neighbourhoods are recounted, not rebuilt.
  std::optional<SweepGeometry> held;
  if (!s.geometry.fresh(s.grid.generation) && s.geometry.value && s.neighbourhoodsFor == s.probes.generation) {
    held = std::move(*s.geometry.value);
    s.geometry.value.reset();
  }
  const SweepGeometry& out = s.geometry.get(s.grid.generation, m_counts.geometry, [&] {
    if (held) return recountSweepGeometry(std::move(*held), g, m_params.kernel);
    if (m_memoryLimit) {
      const SweepCost c = cost();
      requireMemory("the sweep of " + describeSweep(c), c.peakBytes, m_memoryLimit());
    }
    SweepGeometry built = buildSweepGeometry(*s.particles.value, s.probes.value->ids, g, m_params.kernel, m_control);
    s.neighbourhoodsFor = s.probes.generation;
    ++m_counts.neighbourhoods;
    return built;
  });
  if (s.baton && (s.baton->holder == nullptr || !servesProbes(*s.baton->holder, s))) s.baton->holder = &s;
  return out;
}

const DensityTable& Study::densities() {
  const SweepGeometry& g = geometry();
  return m_stages->densities.get(m_stages->geometry.generation, m_counts.densities, [&] {
    return buildDensityTable(*m_stages->particles.value, g.grid, g.kernel, m_control);
  });
}

const PressureTable& Study::partialPressure() {
  const DensityTable& d = densities();
  Stages& s = *m_stages;
  // A new γ writes its table over the last one's memory.
  return s.pressure.getReusing(s.pressureKey(m_params), m_counts.pressure, [&](auto&& stale) {
    return buildPressureTable(d, Polytrope{m_params.gamma, 1.0}, m_control, std::move(stale).value_or(PressureTable{}),
                              grid().mainSize());
  });
}

const PressureTable& Study::pressure() {
  partialPressure();
  m_stages->needPressure(std::numeric_limits<std::size_t>::max());
  return *m_stages->pressure.value;
}

SweepContext Study::context() {
  partialPressure();
  Stages& s = *m_stages;
  SweepContext c{*s.particles.value, *s.geometry.value, *s.densities.value, *s.pressure.value,
                 Polytrope{m_params.gamma, 1.0}};
  c.needPressure = &s.needPressure;
  return c;
}

Vec3 Study::fieldAt(std::size_t p, double h) {
  const SweepContext c = context();
  if (const std::size_t k = c.geometry.grid.cellOf(h); k != HGrid::npos) m_stages->needPressure(k + 2);
  return normalisation().field() * sweepFieldAt(c, p, h);
}

void Study::setShare(Collective* comm) {
  if (comm == m_share) return;
  m_share = comm;
  // The rescaled copies are keyed by their stage's generation, and the shared and the one-process stages
  // count theirs apart: drop the copies, so neither path's can be handed out for the other's.
  Stages& s = *m_stages;
  s.curvesAt = {};
  s.optimaAt = {};
}

std::vector<Vec3> Study::unitExact() {
  Stages& s = *m_stages;
  const ParticleSet& ps = unitParticles();
  const IdList& ids = probes().ids;
  std::vector<Vec3> out;
  if (!s.exact) {
    for (const ParticleId id : ids) out.push_back(exactPressureField(s.unitModel, Polytrope{m_params.gamma, 1.0}, ps.positions().col(id)));
    return out;
  }
  Positions at(3, static_cast<Eigen::Index>(ids.size()));
  for (std::size_t p = 0; p < ids.size(); ++p) at.col(static_cast<Eigen::Index>(p)) = ps.positions().col(ids[p]);
  s.userExact = s.exact(at, Polytrope{m_params.gamma, m_params.K});
  if (s.userExact.size() != ids.size())
    throw std::invalid_argument("the exact field gave " + std::to_string(s.userExact.size()) + " vectors for " +
                                std::to_string(ids.size()) + " probes");
  // Measured against the unit-normalisation SPH field: E(f a, e) = E(a, e/f) for every error.
  const double f = normalisation().field();
  out = s.userExact;
  for (Vec3& e : out) e /= f;
  return out;
}

const SharedSweep& Study::unitShared() {
  const HGrid& g = grid();
  Stages& s = *m_stages;
  const bool user = static_cast<bool>(s.exact);
  const auto key = std::make_tuple(s.grid.generation, m_params.gamma, m_params.rc, m_params.optimum, s.exactGeneration,
                                   user ? m_params.mass : 0.0, user ? m_params.K : 0.0);
  return s.shared.get(key, m_counts.curves, [&] {
    ++m_counts.optima;
    return sharedSweep(unitParticles(), s.probes.value->ids, g, m_params.kernel, Polytrope{m_params.gamma, 1.0},
                       unitExact(), m_params.optimum, *m_share, m_control);
  });
}

const std::vector<ProbeCurves>& Study::unitCurves() {
  if (m_share != nullptr) return unitShared().curves;
  const SweepContext c = context();
  Stages& s = *m_stages;
  return s.curves.get(s.curvesKey(m_params), m_counts.curves,
                      [&] { return computeCurves(c, unitExact(), m_params.optimum.window, m_control); });
}

const std::vector<ProbeCurves>& Study::curves() {
  const std::vector<ProbeCurves>& unit = unitCurves();
  Stages& s = *m_stages;
  return atNormalisation(unit, m_share != nullptr ? s.shared.generation : s.curves.generation, normalisation(),
                         s.curvesAt, s.copies,
                         [&](std::vector<ProbeCurves>& cv) {
                           if (s.exact)  // the user's own vectors, not e/f·f
                             for (std::size_t p = 0; p < cv.size(); ++p) cv[p].exact = s.userExact[p];
                         });
}

const std::vector<ProbeOptima>& Study::unitOptima() {
  if (m_share != nullptr) return unitShared().optima;
  const std::vector<ProbeCurves>& cv = unitCurves();
  const SweepContext c = context();
  return m_stages->optima.get(std::make_tuple(m_stages->curves.generation, m_params.optimum), m_counts.optima,
                              [&] { return findOptima(c, cv, m_params.optimum, m_control); });
}

const std::vector<ProbeOptima>& Study::optima() {
  const std::vector<ProbeOptima>& unit = unitOptima();
  Stages& s = *m_stages;
  return atNormalisation(unit, m_share != nullptr ? s.shared.generation : s.optima.generation, normalisation(),
                         s.optimaAt, s.copies);
}

namespace {

// The η rule's h at probe p, from the distances the sweep keeps (every particle up to four doublings
// past the whole sample's support, so always enough): solveEtaRule over m_j f(r_j/h).
double etaRuleAtProbe(const SweepContext& c, std::size_t p, double eta) {
  const auto& nb = c.geometry.probes[p];
  const Eigen::VectorXd& m = c.particles.masses();
  const double mi = m[nb.id];
  const KernelKind kernel = c.geometry.kernel;
  const KernelConstants kc = kernelConstants(kernel);
  const double target = kc.invNorm * mi * eta * eta * eta;  // Σ m f(r/h) = m η³/σ
  const std::size_t count = etaNeighbourCount(eta, c.particles.size(), kernel);
  const std::size_t q = std::min(count, nb.r.size() - 1);
  const double start = hForNeighbourCount(nb.r[q - 1], nb.r[q], kc.support);
  const double reach = nb.r.back();
  const double h = solveEtaRule(target, start, [&](double hh, double& S, double& D) {
    if (!(kc.support * hh < reach) && nb.r.size() + 1 < c.particles.size()) return false;
    S = mi * kc.f0;  // the particle itself
    D = 0.0;
    for (std::size_t k = 0; k < nb.r.size() && nb.r[k] < kc.support * hh; ++k)
      addEtaTerm(nb.r[k], m[nb.j[k]], hh, S, D, kernel);
    return true;
  });
  if (std::isnan(h)) throw std::invalid_argument(noEtaRootMessage(static_cast<long long>(nb.id)));
  if (!(h > 0.0)) throw std::runtime_error("the eta rule's h of probe " + std::to_string(nb.id) + " lies beyond its neighbours");
  return h;
}

}  // namespace

const std::vector<DoubleKernelEstimate>& Study::doubleKernel() {
  const bool fromEmod = std::holds_alternative<ModulusFromEmod>(m_params.modulus);
  // The fixed-count rule needs no optimum: it depends on the curves' generation only. The rule itself is
  // in the key, so the two kinds of upstream generation never meet.
  const std::uint64_t upstream =
      fromEmod ? (unitOptima(), m_stages->optima.generation) : (unitCurves(), m_stages->curves.generation);
  const SweepContext c = context();
  const std::vector<DoubleKernelEstimate>& unit = m_stages->doubleKernel.get(
      std::make_tuple(upstream, m_params.ratio, m_params.modulus, m_params.modulusScale), m_counts.doubleKernel,
      [&] {
        m_stages->needPressure(std::numeric_limits<std::size_t>::max());  // h_dir = k·h_mod may lie past the curves
        const auto& cv = *m_stages->curves.value;
        std::vector<DoubleKernelEstimate> out(cv.size());
        LoopErrors errors;  // the η rule's refusals (coincident particles), allocation failures
#pragma omp parallel for schedule(dynamic, 1)
        for (std::size_t p = 0; p < cv.size(); ++p) {
          if (errors.failed()) continue;
          errors.capture([&] {
            double hMod = 0.0;
            if (fromEmod) {
              hMod = (*m_stages->optima.value)[p].byEmod.h;
            } else if (const auto* e = std::get_if<ModulusFromEta>(&m_params.modulus)) {
              hMod = etaRuleAtProbe(c, p, e->eta);
            } else {
              const auto& nb = c.geometry.probes[p];
              const std::size_t want = std::get<ModulusFromCount>(m_params.modulus).neighbours;
              const std::size_t q = std::min(want, nb.r.size() - 1);
              hMod = hForNeighbourCount(nb.r[q - 1], nb.r[q], kernelConstants(c.geometry.kernel).support);
            }
            hMod *= m_params.modulusScale;
            out[p] = doubleKernelAt(c, p, cv[p].exact, hMod, m_params.ratio * hMod);
          });
        }
        errors.rethrow();
        return out;
      });
  Stages& s = *m_stages;
  return atNormalisation(unit, s.doubleKernel.generation, normalisation(), s.doubleKernelAt, s.copies);
}

}  // namespace sphx
