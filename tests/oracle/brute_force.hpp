#pragma once
// Brute-force O(N²) oracles: every pair visited in index order, the kernel of eq. (2) written out
// again from the paper, no tree, no shared code with the estimators beyond the data types.
#include <vector>

#include "sphx/types.hpp"

namespace sphx::oracle {

// eq. (2) and its radial derivative, written directly from the paper.
double kernelW(double r, double h);
double kernelDwdr(double r, double h);

// Per-particle h for `count` neighbours: 2h midway between the count-th and (count+1)-th nearest
// other particle, from a full sort of all N distances.
std::vector<double> fixedNeighbourH(const Positions& x, std::size_t count);

// eq. (4) for every particle with its own h.
std::vector<double> density(const Positions& x, const Eigen::VectorXd& m, const std::vector<double>& h);

struct Field {
  Positions value;           // eq. (3) at every particle
  std::vector<double> scale;  // Σ_j |term_j|: the size of the terms that cancel in the sum
  std::vector<unsigned> neighbours;
};
// eq. (3), gather form, P = K ρ^γ with K = 1.
Field pressureField(const Positions& x, const Eigen::VectorXd& m, const std::vector<double>& h, double gamma);

// eq. (14) at the points `at`, for a Plummer sphere of radius rc and mass M (untruncated), K = 1.
Positions monteCarlo(const Positions& x, const Eigen::VectorXd& m, double h, double gamma, double rc,
                     double mass, const Positions& at);

}  // namespace sphx::oracle
