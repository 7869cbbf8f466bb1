#include "sphx/cancel.hpp"
#include "sphx/estimators.hpp"

#include <stdexcept>
#include <string>
#include <type_traits>

namespace sphx {

ParticleSet::ParticleSet(Positions positions, Eigen::VectorXd masses)
    : ParticleSet(SharedPositions::own(std::move(positions)), std::move(masses)) {}

ParticleSet::ParticleSet(SharedPositions positions, Eigen::VectorXd masses)
    : m_index(std::move(positions)), m_masses(std::move(masses)) {
  if (m_index.size() == 0) throw std::invalid_argument("there are no particles");
  if (static_cast<std::size_t>(m_masses.size()) != m_index.size())
    throw std::invalid_argument("there must be one mass per particle");
  if (!m_index.points().allFinite()) throw std::invalid_argument("particle positions must be finite");
  if (!m_masses.allFinite() || !(m_masses.array() > 0.0).all())
    throw std::invalid_argument("particle masses must be finite and > 0");
}

const BucketTree& ParticleSet::buckets() const {
  std::call_once(m_buckets->once, [this] { m_buckets->tree = std::make_unique<const BucketTree>(positions(), m_masses); });
  return *m_buckets->tree;
}

ParticleSet ParticleSet::equalMass(Positions positions, double totalMass) {
  return equalMass(SharedPositions::own(std::move(positions)), totalMass);
}

ParticleSet ParticleSet::equalMass(SharedPositions positions, double totalMass) {
  const auto n = static_cast<Eigen::Index>(positions.size());
  if (n == 0) throw std::invalid_argument("there are no particles");
  return {std::move(positions), Eigen::VectorXd::Constant(n, totalMass / static_cast<double>(n))};
}

namespace {

std::uint64_t neighbourSum(const std::vector<std::uint32_t>& nn) {
  std::uint64_t s = 0;
  for (const std::uint32_t c : nn) s += c;
  return s;
}

// The whole field under `rule`, from the engine (every particle at once): usual SPH sums over the
// neighbour lists its h search finds.
WholeField engineField(const BucketTree& tree, const Polytrope& eos, const SmoothingRule& rule,
                       const WorkControl& control, KernelKind kernel) {
  if (const auto* fixed = std::get_if<FixedNeighbours>(&rule))
    return wholeFieldFixedCount(tree, eos, fixed->count, control, kernel);
  if (const auto* e = std::get_if<EtaRule>(&rule)) return wholeFieldEta(tree, eos, e->eta, control, kernel);
  return wholeField(tree, eos, std::vector<double>(tree.size(), std::get<UniformH>(rule).h), control, kernel);
}

void checkIds(const IdList& ids, std::size_t n) {
  for (const ParticleId id : ids)
    if (id >= n)
      throw std::invalid_argument("probe id " + std::to_string(id) + " is out of range: there are " +
                                  std::to_string(n) + " particles (ids 0.." + std::to_string(n - 1) + ")");
}

// The probes and every particle within 2h_i of a probe, sorted, each once.
IdList probesAndNeighbours(const NeighbourIndex& index, const IdList& probes, const std::vector<double>& h,
                           double support) {
  std::vector<char> needed(index.size(), 0);
  for (const ParticleId id : probes) needed[id] = 1;
  LoopErrors errors;
#pragma omp parallel
  {
    std::vector<Neighbour> nb;
    std::vector<ParticleId> found;
#pragma omp for schedule(dynamic, 16) nowait
    for (std::size_t k = 0; k < probes.size(); ++k) {
      if (errors.failed()) continue;
      errors.capture([&] {
        index.withinRadius(index.points().col(probes[k]), support * h[k], nb);
        for (const Neighbour& n : nb) found.push_back(n.index);
      });
    }
#pragma omp critical(sphx_needed_merge)
    for (const ParticleId id : found) needed[id] = 1;
  }
  errors.rethrow();
  IdList out;
  for (std::size_t i = 0; i < needed.size(); ++i)
    if (needed[i] != 0) out.push_back(static_cast<ParticleId>(i));
  return out;
}

}  // namespace

template <SmoothingKernel K>
std::vector<double> sphDensity(const ParticleSet& particles, const IdList& which,
                               const std::vector<double>& h) {
  checkIds(which, particles.size());
  if (h.size() != which.size()) throw std::invalid_argument("sphDensity: one h per particle is needed");
  const PositionsView x = particles.positions();
  const Eigen::VectorXd& m = particles.masses();
  std::vector<double> rho(which.size());
  LoopErrors errors;
#pragma omp parallel
  {
    std::vector<Neighbour> nb;
#pragma omp for schedule(dynamic, 64)
    for (std::size_t k = 0; k < which.size(); ++k) {
      if (errors.failed()) continue;
      errors.capture([&] {
        particles.index().withinRadius(x.col(which[k]), K::kSupport * h[k], nb);
        double sum = 0.0;
        for (const Neighbour& n : nb) sum += m[n.index] * K::evaluate(std::sqrt(n.dist2), h[k]).w;
        rho[k] = sum;  // eq. (4); the self term is in nb since its distance is 0
      });
    }
  }
  errors.rethrow();
  return rho;
}

template <SmoothingKernel K>
FieldEstimate sphPressureField(const ParticleSet& particles, const Polytrope& eos,
                               const SmoothingRule& rule, const IdList& probes, const WorkControl& control) {
  checkIds(probes, particles.size());
  const NeighbourIndex& index = particles.index();
  const PositionsView x = particles.positions();
  const Eigen::VectorXd& m = particles.masses();
  const std::size_t n = particles.size();

  FieldEstimate out;
  out.ids = probes;
  bool everyParticle = probes.size() == n;
  for (std::size_t k = 0; everyParticle && k < n; ++k) everyParticle = probes[k] == k;
  constexpr KernelKind kind = kernelKindOf<K>();
  if (everyParticle) {
    checkSmoothingRule(rule, n, kind);
    const BucketTree& tree = particles.buckets();
    WholeField w = engineField(tree, eos, rule, control, kind);
    out.h = std::move(w.h);
    out.rho = std::move(w.rho);
    out.neighbours = std::move(w.neighbours);
    out.field = std::move(w.field);
    out.pairs = neighbourSum(out.neighbours);
    return out;
  }
  out.h = smoothingLengths(index, rule, probes, &m, kind);

  // Densities of the probes and their neighbours only (all N when every particle is a probe).
  const IdList needed =
      probes.size() == n ? allParticles(n) : probesAndNeighbours(index, probes, out.h, K::kSupport);
  const std::vector<double> hNeeded = smoothingLengths(index, rule, needed, &m, kind);
  const std::vector<double> rhoNeeded = sphDensity<K>(particles, needed, hNeeded);
  std::vector<double> pOverRho2(n, 0.0);  // P_j/ρ_j², filled where known
  std::vector<double> rhoOf(n, 0.0);
  for (std::size_t k = 0; k < needed.size(); ++k) {
    rhoOf[needed[k]] = rhoNeeded[k];
    pOverRho2[needed[k]] = eos.pressureOverRhoSquared(rhoNeeded[k]);
  }

  out.neighbours.resize(probes.size());
  out.rho.resize(probes.size());
  out.field.resize(3, static_cast<Eigen::Index>(probes.size()));
  LoopErrors errors;
#pragma omp parallel
  {
    std::vector<Neighbour> nb;
#pragma omp for schedule(dynamic, 16)
    for (std::size_t k = 0; k < probes.size(); ++k) {
      if (errors.failed()) continue;
      errors.capture([&] {
        const ParticleId i = probes[k];
        const double hi = out.h[k];
        const Vec3 xi = x.col(i);
        index.withinRadius(xi, K::kSupport * hi, nb);
        Vec3 sum = Vec3::Zero();
        for (const Neighbour& nj : nb) {
          const double r = std::sqrt(nj.dist2);
          if (r == 0.0) continue;  // the self term (and coincident particles): ∇W(0) = 0
          const double dwdr = K::evaluate(r, hi).dwdr;
          const double coeff = m[nj.index] * (pOverRho2[i] + pOverRho2[nj.index]) * dwdr / r;
          sum += coeff * (xi - x.col(nj.index));  // eq. (3)
        }
        out.field.col(static_cast<Eigen::Index>(k)) = sum;
        out.neighbours[k] = static_cast<std::uint32_t>(nb.size() - 1);  // N_n excludes the particle itself
        out.rho[k] = rhoOf[i];
      });
    }
  }
  errors.rethrow();
  out.pairs = neighbourSum(out.neighbours);
  return out;
}

template <SmoothingKernel K>
Positions monteCarloField(const ParticleSet& particles, const PlummerModel& model, const Polytrope& eos,
                          double h, const Positions& at) {
  checkSmoothingRule(UniformH{h}, particles.size());
  const PositionsView x = particles.positions();
  const Eigen::VectorXd& m = particles.masses();
  Positions out(3, at.cols());
  LoopErrors errors;
#pragma omp parallel
  {
    std::vector<Neighbour> nb;
#pragma omp for schedule(dynamic, 16)
    for (Eigen::Index k = 0; k < at.cols(); ++k) {
      if (errors.failed()) continue;
      errors.capture([&] {
        particles.index().withinRadius(at.col(k), K::kSupport * h, nb);
        Vec3 sum = Vec3::Zero();
        for (const Neighbour& nj : nb) {
          const Vec3 xj = x.col(nj.index);
          const double rho = model.density(xj.norm());
          if (!(rho > 0.0)) continue;
          // ∇P/ρ² = (∇P/ρ)/ρ at the particle, eq. (14)
          const Vec3 gradPOverRho2 = exactPressureField(model, eos, xj) / rho;
          sum += (m[nj.index] * K::evaluate(std::sqrt(nj.dist2), h).w) * gradPOverRho2;
        }
        out.col(k) = sum;
      });
    }
  }
  errors.rethrow();
  return out;
}

FieldEstimate doubleKernelField(const ParticleSet& particles, const Polytrope& eos, const SmoothingRule& modulus,
                                double ratio, const WorkControl& control, KernelKind kernel) {
  if (!(ratio > 0.0) || !std::isfinite(ratio)) throw std::invalid_argument("the kernel ratio k must be > 0");
  const std::size_t n = particles.size();
  checkSmoothingRule(modulus, n, kernel);
  const BucketTree& tree = particles.buckets();
  WholeField mod = engineField(tree, eos, modulus, control, kernel);
  std::vector<double> hDir(mod.h);
  for (double& h : hDir) h *= ratio;
  const WholeField dir = wholeField(tree, eos, std::move(hDir), control, kernel);
  FieldEstimate out;
  out.ids = allParticles(n);
  out.h = std::move(mod.h);
  out.rho = std::move(mod.rho);
  out.neighbours = std::move(mod.neighbours);
  out.pairs = neighbourSum(out.neighbours) + neighbourSum(dir.neighbours);
  out.field.resize(3, static_cast<Eigen::Index>(n));
  for (Eigen::Index i = 0; i < out.field.cols(); ++i)
    out.field.col(i) = combineDoubleKernel(mod.field.col(i), dir.field.col(i));
  return out;
}

FieldEstimate sphPressureField(const ParticleSet& particles, const Polytrope& eos, const SmoothingRule& rule,
                               const IdList& probes, KernelKind kernel, const WorkControl& control) {
  return withKernel(kernel, [&]<class K>(K) { return sphPressureField<K>(particles, eos, rule, probes, control); });
}

// Each kernel the program offers is instantiated here once.
#define SPHX_INSTANTIATE(K)                                                                                        \
  template std::vector<double> sphDensity<K>(const ParticleSet&, const IdList&, const std::vector<double>&);     \
  template FieldEstimate sphPressureField<K>(const ParticleSet&, const Polytrope&, const SmoothingRule&,         \
                                             const IdList&, const WorkControl&);                                 \
  template Positions monteCarloField<K>(const ParticleSet&, const PlummerModel&, const Polytrope&, double,       \
                                        const Positions&);
SPHX_INSTANTIATE(CubicSpline)
SPHX_INSTANTIATE(QuarticSpline)
SPHX_INSTANTIATE(QuinticSpline)
SPHX_INSTANTIATE(WendlandC2Kernel)
SPHX_INSTANTIATE(WendlandC4Kernel)
SPHX_INSTANTIATE(WendlandC6Kernel)
#undef SPHX_INSTANTIATE

}  // namespace sphx
