#include "oracle/brute_force.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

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

struct Spline {  // Σ c_k max(0, b_k − v)ⁿ
  int n;
  std::vector<std::pair<double, double>> terms;  // (c_k, b_k)
  double sigma;
};
const Spline& splineOf(KernelKind k) {
  static const double pi = std::numbers::pi;
  static const Spline m5{4, {{1.0, 2.5}, {-5.0, 1.5}, {10.0, 0.5}}, 1.0 / (20.0 * pi)};
  static const Spline m6{5, {{1.0, 3.0}, {-6.0, 2.0}, {15.0, 1.0}}, 1.0 / (120.0 * pi)};
  return k == KernelKind::M5 ? m5 : m6;
}
struct Wendland {  // σ (1 − v/2)ⁿ Σ p_k v^k
  int n;
  std::vector<double> p;
  double sigma;
};
const Wendland& wendlandOf(KernelKind k) {
  static const double pi = std::numbers::pi;
  static const Wendland c2{4, {1.0, 2.0}, 21.0 / (16.0 * pi)};
  static const Wendland c4{6, {1.0, 3.0, 35.0 / 12.0}, 495.0 / (256.0 * pi)};
  static const Wendland c6{8, {1.0, 4.0, 25.0 / 4.0, 4.0}, 1365.0 / (512.0 * pi)};
  return k == KernelKind::WendlandC2 ? c2 : k == KernelKind::WendlandC4 ? c4 : c6;
}
bool isSpline(KernelKind k) { return k == KernelKind::M5 || k == KernelKind::M6; }

// xⁿ by repeated multiplication (n ≥ 0).
double ipow(double x, int n) {
  double y = 1.0;
  for (int i = 0; i < n; ++i) y *= x;
  return y;
}

// {f(v), f'(v)} of the shape, σ left out.
std::pair<double, double> shapeOf(KernelKind k, double v) {
  if (isSpline(k)) {
    const Spline& s = splineOf(k);
    double f = 0.0, fp = 0.0;
    for (const auto& [c, b] : s.terms)
      if (v < b) {
        f += c * ipow(b - v, s.n);
        fp -= c * s.n * ipow(b - v, s.n - 1);
      }
    return {f, fp};
  }
  const Wendland& w = wendlandOf(k);
  if (!(v < 2.0)) return {0.0, 0.0};
  double poly = 0.0, dpoly = 0.0;
  for (std::size_t i = 0; i < w.p.size(); ++i) {
    poly += w.p[i] * ipow(v, static_cast<int>(i));
    if (i > 0) dpoly += static_cast<double>(i) * w.p[i] * ipow(v, static_cast<int>(i) - 1);
  }
  const double t = 1.0 - 0.5 * v;
  return {ipow(t, w.n) * poly, ipow(t, w.n) * dpoly - 0.5 * w.n * ipow(t, w.n - 1) * poly};
}
double sigmaOf(KernelKind k) { return isSpline(k) ? splineOf(k).sigma : wendlandOf(k).sigma; }

// The same squared distance as a kd-tree computes: (Δx)² + (Δy)² + (Δz)², in that order.
double dist2(const Positions& x, Eigen::Index i, Eigen::Index j) {
  const double dx = x(0, i) - x(0, j);
  const double dy = x(1, i) - x(1, j);
  const double dz = x(2, i) - x(2, j);
  return dx * dx + dy * dy + dz * dz;
}
bool inside(double d2, double h, double zeta = 2.0) { return d2 < (zeta * h) * (zeta * h); }
}  // namespace

double supportOf(KernelKind k) {
  if (k == KernelKind::M5) return 2.5;
  if (k == KernelKind::M6) return 3.0;
  return 2.0;
}

double kernelW(KernelKind k, double r, double h) {
  if (k == KernelKind::M4) return kernelW(r, h);
  return sigmaOf(k) / (h * h * h) * shapeOf(k, r / h).first;
}

double kernelDwdr(KernelKind k, double r, double h) {
  if (k == KernelKind::M4) return kernelDwdr(r, h);
  return sigmaOf(k) / (h * h * h * h) * shapeOf(k, r / h).second;
}

std::vector<double> fixedNeighbourH(const Positions& x, std::size_t count, KernelKind k) {
  const Eigen::Index n = x.cols();
  std::vector<double> h(static_cast<std::size_t>(n));
  std::vector<double> d(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) d[static_cast<std::size_t>(j)] = std::sqrt(dist2(x, i, j));
    std::sort(d.begin(), d.end());  // d[0] = 0 is the particle itself
    h[static_cast<std::size_t>(i)] = 0.5 * (d[count] + d[count + 1]) / supportOf(k);
  }
  return h;
}

std::vector<double> density(const Positions& x, const Eigen::VectorXd& m, const std::vector<double>& h,
                            KernelKind k) {
  const double zeta = supportOf(k);
  const Eigen::Index n = x.cols();
  std::vector<double> rho(static_cast<std::size_t>(n), 0.0);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double hi = h[static_cast<std::size_t>(i)];
    for (Eigen::Index j = 0; j < n; ++j) {
      const double d2 = dist2(x, i, j);
      if (inside(d2, hi, zeta)) rho[static_cast<std::size_t>(i)] += m[j] * kernelW(k, std::sqrt(d2), hi);
    }
  }
  return rho;
}

Field pressureField(const Positions& x, const Eigen::VectorXd& m, const std::vector<double>& h, double gamma,
                    KernelKind k) {
  const Eigen::Index n = x.cols();
  const double zeta = supportOf(k);
  const std::vector<double> rho = density(x, m, h, k);
  Field f{Positions::Zero(3, n), std::vector<double>(static_cast<std::size_t>(n), 0.0),
          std::vector<unsigned>(static_cast<std::size_t>(n), 0)};
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto si = static_cast<std::size_t>(i);
    const double pi = std::pow(rho[si], gamma) / std::pow(rho[si], 2);
    for (Eigen::Index j = 0; j < n; ++j) {
      if (j == i) continue;
      const double d2 = dist2(x, i, j);
      if (!inside(d2, h[si], zeta)) continue;
      ++f.neighbours[si];
      const double r = std::sqrt(d2);
      if (r == 0.0) continue;
      const auto sj = static_cast<std::size_t>(j);
      const double pj = std::pow(rho[sj], gamma) / std::pow(rho[sj], 2);
      const Vec3 term = m[j] * (pi + pj) * kernelDwdr(k, r, h[si]) * (x.col(i) - x.col(j)) / r;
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

namespace sphx::oracle {

UniformHScan::UniformHScan(const Positions& x, const Eigen::VectorXd& m, std::vector<std::size_t> probes,
                           double gamma, double K, KernelKind kernel)
    : m_n(static_cast<std::size_t>(x.cols())), m_x(x), m_m(m), m_probes(std::move(probes)), m_gamma(gamma), m_K(K),
      m_kernel(kernel), m_zeta(supportOf(kernel)), m_r(m_n * m_n) {
  for (std::size_t i = 0; i < m_n; ++i)
    for (std::size_t j = 0; j < m_n; ++j) {
      m_r[i * m_n + j] = std::sqrt(dist2(x, static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)));
      m_largest = std::max(m_largest, m_r[i * m_n + j]);
    }
  m_smallest = m_largest;
  for (const std::size_t p : m_probes)
    for (std::size_t j = 0; j < m_n; ++j)
      if (j != p) m_smallest = std::min(m_smallest, m_r[p * m_n + j]);
}

std::vector<Vec3> UniformHScan::fieldAt(double h) const {
  std::vector<std::size_t> all(m_probes.size());
  for (std::size_t p = 0; p < all.size(); ++p) all[p] = p;
  return fieldAt(h, all);
}

Vec3 UniformHScan::fieldAtProbe(std::size_t probe, double h) const { return fieldAt(h, {probe})[0]; }

std::vector<Vec3> UniformHScan::fieldAt(double h, const std::vector<std::size_t>& which) const {
  // Only the particles inside some probe's support need their density.
  std::vector<char> needed(m_n, 0);
  for (const std::size_t q : which) {
    const std::size_t p = m_probes[q];
    needed[p] = 1;
    for (std::size_t j = 0; j < m_n; ++j)
      if (m_r[p * m_n + j] < m_zeta * h) needed[j] = 1;
  }
  std::vector<double> a(m_n, 0.0);  // P/ρ² = K ρ^γ / ρ²
  for (std::size_t j = 0; j < m_n; ++j) {
    if (needed[j] == 0) continue;
    double rho = 0.0;
    for (std::size_t k = 0; k < m_n; ++k)
      if (m_r[j * m_n + k] < m_zeta * h)
        rho += m_m[static_cast<Eigen::Index>(k)] * kernelW(m_kernel, m_r[j * m_n + k], h);
    a[j] = m_K * std::pow(rho, m_gamma) / (rho * rho);
  }
  std::vector<Vec3> out;
  for (const std::size_t q : which) {
    const std::size_t i = m_probes[q];
    Vec3 f = Vec3::Zero();
    for (std::size_t j = 0; j < m_n; ++j) {
      const double r = m_r[i * m_n + j];
      if (j == i || !(r < m_zeta * h) || r == 0.0) continue;
      f += m_m[static_cast<Eigen::Index>(j)] * (a[i] + a[j]) * kernelDwdr(m_kernel, r, h) *
           (m_x.col(static_cast<Eigen::Index>(i)) - m_x.col(static_cast<Eigen::Index>(j))) / r;
    }
    out.push_back(f);
  }
  return out;
}

std::vector<Vec3> UniformHScan::exactPlummer(double rc, double mass) const {
  const double rho0 = 3.0 * mass / (4.0 * std::numbers::pi * std::pow(rc, 3));
  std::vector<Vec3> out;
  for (const std::size_t i : m_probes) {
    const Vec3 xi = m_x.col(static_cast<Eigen::Index>(i));
    const double r2 = xi.squaredNorm();
    const double rho = rho0 * std::pow(1.0 + r2 / (rc * rc), -2.5);
    out.push_back(m_K * m_gamma * std::pow(rho, m_gamma - 2.0) * (-5.0 * rho / (rc * rc + r2)) * xi);
  }
  return out;
}

std::size_t UniformHScan::neighboursAt(std::size_t probe, double h) const {
  std::size_t c = 0;
  const std::size_t i = m_probes[probe];
  for (std::size_t j = 0; j < m_n; ++j)
    if (j != i && m_r[i * m_n + j] < m_zeta * h) ++c;
  return c;
}

}  // namespace sphx::oracle
