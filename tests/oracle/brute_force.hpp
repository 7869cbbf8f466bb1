#pragma once
// Brute-force O(N²) oracles: every pair visited in index order, the kernel of eq. (2) written out
// again from the paper, no tree, no shared code with the estimators beyond the data types.
#include <vector>

#include "sphx/kernel.hpp"
#include "sphx/types.hpp"

namespace sphx::oracle {

// eq. (2) and its radial derivative, written directly from the paper.
double kernelW(double r, double h);
double kernelDwdr(double r, double h);

// Every kernel of issue 14, written again from its definition and sharing nothing with kernel.hpp but
// the enum: the B-splines as truncated-power sums Σ c_k max(0, b_k − v)ⁿ (Price 2012, eqs. 6–8) and
// their derivatives term by term; the Wendland kernels as (1 − v/2)ⁿ P(v) with the product rule; σ from
// the literature (M5 1/(20π), M6 1/(120π), C2 21/(16π), C4 495/(256π), C6 1365/(512π)).
double supportOf(KernelKind k);  // ζ: the support is ζh
double kernelW(KernelKind k, double r, double h);
double kernelDwdr(KernelKind k, double r, double h);

// Per-particle h for `count` neighbours: 2h midway between the count-th and (count+1)-th nearest
// other particle, from a full sort of all N distances.
std::vector<double> fixedNeighbourH(const Positions& x, std::size_t count, KernelKind k = KernelKind::M4);

// eq. (4) for every particle with its own h.
std::vector<double> density(const Positions& x, const Eigen::VectorXd& m, const std::vector<double>& h,
                            KernelKind k = KernelKind::M4);

struct Field {
  Positions value;           // eq. (3) at every particle
  std::vector<double> scale;  // Σ_j |term_j|: the size of the terms that cancel in the sum
  std::vector<unsigned> neighbours;
};
// eq. (3), gather form, P = K ρ^γ with K = 1.
Field pressureField(const Positions& x, const Eigen::VectorXd& m, const std::vector<double>& h, double gamma,
                    KernelKind k = KernelKind::M4);

// eq. (14) at the points `at`, for a Plummer sphere of radius rc and mass M (untruncated), K = 1.
Positions monteCarlo(const Positions& x, const Eigen::VectorXd& m, double h, double gamma, double rc,
                     double mass, const Positions& at);

}  // namespace sphx::oracle

namespace sphx::oracle {

// eq. (3) with one h shared by every particle, at a few probes, for many h: the pair distances are
// tabulated once (N² doubles); every evaluation then sums eq. (4) over all pairs and eq. (3) over every
// other particle, in index order, P = K ρ^γ, with the kernels written out above. For dense scans of E(h)
// that share no code with the sweep.
class UniformHScan {
 public:
  UniformHScan(const Positions& x, const Eigen::VectorXd& m, std::vector<std::size_t> probes, double gamma,
               double K = 1.0, KernelKind kernel = KernelKind::M4);
  // The field at each probe (in the order given) for this h.
  std::vector<Vec3> fieldAt(double h) const;
  Vec3 fieldAtProbe(std::size_t probe, double h) const;  // one probe only (its neighbours' densities)
  // The exact ∇P/ρ of a Plummer sphere of radius rc and mass M at each probe, written out again:
  // ∇P/ρ = K γ ρ^(γ−2) ∇ρ with ρ = ρ0 (1 + r²/rc²)^(−5/2) and ∇ρ = −5 ρ x/(rc² + r²).
  std::vector<Vec3> exactPlummer(double rc, double mass) const;
  std::size_t neighboursAt(std::size_t probe, double h) const;  // others with r < ζh
  double largestDistance() const noexcept { return m_largest; }
  double smallestProbeDistance() const noexcept { return m_smallest; }  // nearest other to any probe

 private:
  std::vector<Vec3> fieldAt(double h, const std::vector<std::size_t>& which) const;
  std::size_t m_n;
  Positions m_x;
  Eigen::VectorXd m_m;
  std::vector<std::size_t> m_probes;
  double m_gamma, m_K;
  KernelKind m_kernel;
  double m_zeta;
  std::vector<double> m_r;  // m_r[i·N + j]
  double m_largest = 0.0, m_smallest = 0.0;
};

}  // namespace sphx::oracle
