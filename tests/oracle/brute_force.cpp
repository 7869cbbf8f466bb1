#include "oracle/brute_force.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace sphx::oracle {

double kernelW(double r, double h) {
  const double v = r / h;
  const double c = 1.0 / (std::numbers::pi * std::pow(h, 3));
  if (v <= 1.0) return c * (1.0 - 1.5 * std::pow(v, 2) + 0.75 * std::pow(v, 3));
  if (v <= 2.0) return c * std::pow(2.0 - v, 3) / 4.0;
  return 0.0;
}

double kernelDwdr(double r, double h) {
  const double v = r / h;
  const double c = 1.0 / (std::numbers::pi * std::pow(h, 4));
  if (v <= 1.0) return c * (-3.0 * v + 2.25 * std::pow(v, 2));
  if (v <= 2.0) return c * (-0.75 * std::pow(2.0 - v, 2));
  return 0.0;
}

namespace {
// The same squared distance as a kd-tree computes: (Δx)² + (Δy)² + (Δz)², in that order.
double dist2(const Positions& x, Eigen::Index i, Eigen::Index j) {
  const double dx = x(0, i) - x(0, j);
  const double dy = x(1, i) - x(1, j);
  const double dz = x(2, i) - x(2, j);
  return dx * dx + dy * dy + dz * dz;
}
bool inside(double d2, double h) { return d2 < (2.0 * h) * (2.0 * h); }
}  // namespace

std::vector<double> fixedNeighbourH(const Positions& x, std::size_t count) {
  const Eigen::Index n = x.cols();
  std::vector<double> h(static_cast<std::size_t>(n));
  std::vector<double> d(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) d[static_cast<std::size_t>(j)] = std::sqrt(dist2(x, i, j));
    std::sort(d.begin(), d.end());  // d[0] = 0 is the particle itself
    h[static_cast<std::size_t>(i)] = 0.25 * (d[count] + d[count + 1]);
  }
  return h;
}

std::vector<double> density(const Positions& x, const Eigen::VectorXd& m, const std::vector<double>& h) {
  const Eigen::Index n = x.cols();
  std::vector<double> rho(static_cast<std::size_t>(n), 0.0);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double hi = h[static_cast<std::size_t>(i)];
    for (Eigen::Index j = 0; j < n; ++j) {
      const double d2 = dist2(x, i, j);
      if (inside(d2, hi)) rho[static_cast<std::size_t>(i)] += m[j] * kernelW(std::sqrt(d2), hi);
    }
  }
  return rho;
}

Field pressureField(const Positions& x, const Eigen::VectorXd& m, const std::vector<double>& h, double gamma) {
  const Eigen::Index n = x.cols();
  const std::vector<double> rho = density(x, m, h);
  Field f{Positions::Zero(3, n), std::vector<double>(static_cast<std::size_t>(n), 0.0),
          std::vector<unsigned>(static_cast<std::size_t>(n), 0)};
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto si = static_cast<std::size_t>(i);
    const double pi = std::pow(rho[si], gamma) / std::pow(rho[si], 2);
    for (Eigen::Index j = 0; j < n; ++j) {
      if (j == i) continue;
      const double d2 = dist2(x, i, j);
      if (!inside(d2, h[si])) continue;
      ++f.neighbours[si];
      const double r = std::sqrt(d2);
      if (r == 0.0) continue;
      const auto sj = static_cast<std::size_t>(j);
      const double pj = std::pow(rho[sj], gamma) / std::pow(rho[sj], 2);
      const Vec3 term = m[j] * (pi + pj) * kernelDwdr(r, h[si]) * (x.col(i) - x.col(j)) / r;
      f.value.col(i) += term;
      f.scale[si] += term.norm();
    }
  }
  return f;
}

Positions monteCarlo(const Positions& x, const Eigen::VectorXd& m, double h, double gamma, double rc,
                     double mass, const Positions& at) {
  const double rho0 = 3.0 * mass / (4.0 * std::numbers::pi * std::pow(rc, 3));
  Positions out = Positions::Zero(3, at.cols());
  for (Eigen::Index k = 0; k < at.cols(); ++k) {
    for (Eigen::Index j = 0; j < x.cols(); ++j) {
      const Vec3 d = at.col(k) - x.col(j);
      if (!inside(d.squaredNorm(), h)) continue;
      const double r2 = x.col(j).squaredNorm();
      const double rho = rho0 * std::pow(1.0 + r2 / (rc * rc), -2.5);
      // ∇P = γ ρ^(γ−1) ∇ρ and ∇ρ = −5 ρ x / (rc² + r²)
      const Vec3 gradP = gamma * std::pow(rho, gamma - 1.0) * (-5.0 * rho / (rc * rc + r2)) * x.col(j);
      out.col(k) += m[j] * kernelW(d.norm(), h) * gradP / (rho * rho);
    }
  }
  return out;
}

}  // namespace sphx::oracle
