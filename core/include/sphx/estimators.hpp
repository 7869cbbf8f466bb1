#pragma once
// SPH estimators of the density, eq. (4), and of the pressure field ∇P/ρ, eq. (3), and the
// Monte-Carlo estimator of eq. (14).
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "sphx/cancel.hpp"
#include "sphx/eos.hpp"
#include "sphx/field_engine.hpp"
#include "sphx/kernel.hpp"
#include "sphx/neighbours.hpp"
#include "sphx/plummer.hpp"
#include "sphx/smoothing.hpp"
#include "sphx/types.hpp"

namespace sphx {

// Positions, masses and the neighbour index built over them.
class ParticleSet {
 public:
  // Throws std::invalid_argument for an empty set, a size mismatch, non-finite positions or
  // masses that are not finite and > 0.
  ParticleSet(Positions positions, Eigen::VectorXd masses);
  // The same over positions kept alive elsewhere (SharedPositions::borrow): nothing is copied.
  ParticleSet(SharedPositions positions, Eigen::VectorXd masses);
  // Every particle gets totalMass / N.
  static ParticleSet equalMass(Positions positions, double totalMass = 1.0);
  static ParticleSet equalMass(SharedPositions positions, double totalMass = 1.0);

  std::size_t size() const noexcept { return m_index.size(); }
  PositionsView positions() const noexcept { return m_index.points(); }
  const Eigen::VectorXd& masses() const noexcept { return m_masses; }
  const NeighbourIndex& index() const noexcept { return m_index; }
  // The k-d-ordered clusters of the whole-field engine, built on first use (thread-safe), so a set
  // that only ever serves probes never pays for them.
  const BucketTree& buckets() const;

 private:
  struct LazyBuckets {
    std::once_flag once;
    std::unique_ptr<const BucketTree> tree;
  };
  NeighbourIndex m_index;
  Eigen::VectorXd m_masses;
  std::shared_ptr<LazyBuckets> m_buckets = std::make_shared<LazyBuckets>();
};

// eq. (4) with the self term: ρ_i = Σ_j m_j W(r_ij, h_i), for each listed particle with its own h.
template <SmoothingKernel K = CubicSpline>
std::vector<double> sphDensity(const ParticleSet& particles, const IdList& which,
                               const std::vector<double>& h);

struct FieldEstimate {
  IdList ids;                            // the probes, in the order asked
  std::vector<double> h;                 // each probe's kernel size
  std::vector<std::uint32_t> neighbours;  // N_n: other particles with r_ij < ζh (2h for M4)
  std::vector<double> rho;               // SPH density of the probe, eq. (4)
  Positions field;                       // SPH ∇P/ρ, one column per probe, eq. (3)
  // Σ N_n over every kernel size the estimate used (h_mod and h_dir for the double kernel): the pair
  // interactions of one pass, a cost measure that does not depend on the machine.
  std::uint64_t pairs = 0;
};

// eq. (3) with the masses restored, in gather form:
//   (∇P/ρ)_i = Σ_j m_j (P_i/ρ_i² + P_j/ρ_j²) ∇_i W(r_i − r_j, h_i),
// where every ρ is the SPH density of eq. (4) with that particle's own h. Only the probes and their
// neighbours get a density; nothing else is computed. With every particle as a probe (0 … N−1 in order)
// it runs the whole-field engine instead (for every kernel). N_n counts the others within the kernel's
// support ζh (2h for M4). Throws std::invalid_argument for ids ≥ N or a
// rule that does not fit N. The engine polls `control` (sphx/field_engine.hpp).
template <SmoothingKernel K = CubicSpline>
FieldEstimate sphPressureField(const ParticleSet& particles, const Polytrope& eos,
                               const SmoothingRule& rule, const IdList& probes, const WorkControl& control = {});

// The same with the kernel chosen at run time.
FieldEstimate sphPressureField(const ParticleSet& particles, const Polytrope& eos, const SmoothingRule& rule,
                               const IdList& probes, KernelKind kernel, const WorkControl& control = {});

// The double kernel's vector: the modulus of `modulus`, the direction of `direction` (0 if that is 0).
inline Vec3 combineDoubleKernel(const Vec3& modulus, const Vec3& direction) {
  const double nd = direction.norm();
  return nd > 0.0 ? Vec3(modulus.norm() / nd * direction) : Vec3(Vec3::Zero());
}

// The double-kernel estimate at every particle (the paper's Sect. 3.1 recipe): the modulus of eq. (3)
// with each particle's h_mod from `modulus`, the direction with h_dir = ratio · h_mod (every density
// recomputed at h_dir too). `h` holds h_mod and `neighbours` N_n at h_mod. Throws like sphPressureField,
// and for ratio ≤ 0.
FieldEstimate doubleKernelField(const ParticleSet& particles, const Polytrope& eos, const SmoothingRule& modulus,
                                double ratio, const WorkControl& control = {}, KernelKind kernel = KernelKind::M4);

// eq. (14), the Monte-Carlo estimate at arbitrary points: Σ_i m_i ∇P(r_i)/ρ(r_i)² W(r − r_i, h), with
// the exact ρ and ∇P of the model at the particles (the paper's 1/N is m_i for M = 1).
template <SmoothingKernel K = CubicSpline>
Positions monteCarloField(const ParticleSet& particles, const PlummerModel& model, const Polytrope& eos,
                          double h, const Positions& at);

}  // namespace sphx
