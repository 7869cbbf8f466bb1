#pragma once
// How each particle's kernel size h is chosen.
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <variant>
#include <vector>

#include "sphx/kernel.hpp"
#include "sphx/neighbours.hpp"
#include "sphx/types.hpp"

namespace sphx {

// One h for every particle, as in the paper's Sect. 3.1.
struct UniformH {
  double h;
};
// "Usual SPH": each particle's h encloses a fixed number of other particles within 2h.
struct FixedNeighbours {
  std::size_t count;
};
// The η rule of GADGET, SWIFT and Phantom: h_i = η (m_i/ρ_i)^{1/3}, with ρ_i from eq. (4) at h_i itself.
struct EtaRule {
  double eta = 1.2;
};
using SmoothingRule = std::variant<UniformH, FixedNeighbours, EtaRule>;

// η must exceed (σ f(0))^(1/3), π^(−1/3) ≈ 0.683 for M4 (below it the particle alone, W(0) m_i, outweighs
// m_i η³/h³ at every h), and be finite; N must be at least 3. Throws std::invalid_argument otherwise.
void checkEtaRule(double eta, std::size_t n, KernelKind kernel = KernelKind::M4);

// The neighbour count of the η rule in a uniform distribution, (4π/3)(ζη)³ for support ζh (57.9 for M4
// at η = 1.2), clamped to [1, N − 2]: the start of the search for h.
std::size_t etaNeighbourCount(double eta, std::size_t n, KernelKind kernel = KernelKind::M4);

// One neighbour's share of solveEtaRule's sums: S += m f(r/h), D += m v f'(v) (f of eq. (2), or the
// kernel's shape); nothing outside the support r < ζh.
void addEtaTerm(double r, double m, double h, double& S, double& D, KernelKind kernel = KernelKind::M4);

// The message of the std::invalid_argument thrown where the η rule has no root at a particle.
std::string noEtaRootMessage(long long particle);
// The same where m η³/σ is not below f(0) M (S(h) never reaches it).
std::string etaTooMassiveMessage(long long particle, KernelKind kernel);

// The root h of S(h) = target, where S(h) = Σ_j m_j f(r_j/h) never decreases (f of eq. (2)), by Newton's
// method kept inside a bracket (bisection where a step would leave it), until the residual is at the
// rounding of the sum or the step or bracket is a few ulps of h (so h is the root to a few ulps). sums(h,
// S, D) gives S and D = Σ_j m_j v f'(v) (so dS/dh = −D/h), or returns false when h lies beyond what
// its candidates cover; solveEtaRule then returns −1. It returns NaN where there is no root: S(h → 0)
// (the mass coincident with the particle, itself included) already exceeds target. The η rule is
// target = m_i η³/σ (π m_i η³ for M4).
// One root search of solveEtaRule, a step at a time (so that several particles can go in lockstep).
struct EtaNewton {
  double target = 0.0;
  double h = 0.0;  // the next h to evaluate, or the root once done
  double lo = 0.0, hi = std::numeric_limits<double>::infinity();
  int steps = 0;
  bool done = false;
  bool failed = false;  // no root: S > target at every h tried down to h·2⁻⁴⁰⁰ (coincident mass outweighs it)
  // S and D at h; moves h to the next value to evaluate, or sets done.
  void step(double S, double D) {
    const double G = S - target;
    // A residual at the rounding of the sum: h is then the root to about S/|D| ulps (S/|D| = O(1)).
    if (std::abs(G) <= 4e-16 * target) {
      done = true;
      return;
    }
    if (++steps >= 400) {  // a bracket halves at least every other step: 400 leave no root unfound
      done = failed = true;
      return;
    }
    (G < 0.0 ? lo : hi) = h;
    double next = D < 0.0 ? h + G * h / D : std::numeric_limits<double>::quiet_NaN();  // h − G/(dS/dh)
    if (!(next > lo && next < hi)) next = std::isfinite(hi) ? 0.5 * (lo + hi) : 2.0 * h;
    done = std::abs(next - h) <= 4e-16 * h || (std::isfinite(hi) && hi - lo <= 4e-16 * hi);
    h = next;
  }
};

template <class Sums>
double solveEtaRule(double target, double h, Sums&& sums) {
  EtaNewton s{target, h};
  while (!s.done) {
    double S = 0.0, D = 0.0;
    if (!sums(s.h, S, D)) return -1.0;
    s.step(S, D);
  }
  return s.failed ? std::numeric_limits<double>::quiet_NaN() : s.h;
}

// The fixed-count rule: given the distances of the count-th and (count+1)-th nearest other particle,
// the support ζh (2h for M4) lies midway between them, so exactly `count` others are within it (unless
// the two tie).
constexpr double hForNeighbourCount(double countth, double next, double support = 2.0) noexcept {
  return 0.5 * (countth + next) / support;
}

// The h of each listed particle. For FixedNeighbours, 2h is the midpoint between the count-th and the
// (count+1)-th nearest other particle, so exactly `count` others lie within 2h unless those two
// distances tie. Throws std::invalid_argument for h ≤ 0, count == 0, count ≥ N − 1, or where more than
// count + 1 particles coincide (h would be 0).
// For EtaRule the masses are needed (std::invalid_argument without them).
// `kernel` sets the support of the count and the shape and σ of the η rule.
std::vector<double> smoothingLengths(const NeighbourIndex& index, const SmoothingRule& rule,
                                     const IdList& which, const Eigen::VectorXd* masses = nullptr,
                                     KernelKind kernel = KernelKind::M4);

// Validates the rule against N without computing anything; throws as smoothingLengths does.
void checkSmoothingRule(const SmoothingRule& rule, std::size_t n, KernelKind kernel = KernelKind::M4);

}  // namespace sphx
