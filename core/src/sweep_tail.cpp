// The tail bound of the sweep's curves (README "The global optimum"), for every kernel.
#include <algorithm>
#include <cmath>
#include <type_traits>
#include <vector>

#include "sphx/kernel.hpp"
#include "sweep_internal.hpp"

namespace sphx::detail {

namespace {

// |f'(v)| of a kernel's shape f (W = σ f(r/h)/h³): ∂W/∂r = σ f'(r/h)/h⁴, so at h = 1 it is −∂W/∂r/σ.
template <class K>
double kernelSlope(double v) noexcept {
  return -K::evaluate(v, 1.0).dwdr / K::kNorm;
}

// v* and ψ(v*). For M4 in closed form; for the other kernels from 4096 samples of ψ, the best refined by
// golden sections. Where the samples do not rise all the way to v* (so ψ(min(r/H, v*)) might not bound
// ψ over v ≤ r/H), v* = 0: every term takes ψ_max, a weaker bound that holds for any ψ. ψ_max is raised by
// 1e-9 relative to cover the refinement's tolerance.
template <class K>
TailShape tailShapeOf(double gamma) {
  TailShape t;
  if (!(gamma > 1.0 / 3.0)) return t;  // ψ does not vanish at v → 0: no bound
  const double a = 3.0 * gamma - 2.0;
  t.usable = true;
  if constexpr (std::is_same_v<K, CubicSpline>) {
    // dψ/dv = 0: on the inner piece v = 4(a+1)/(3(a+2)), inside it for a < 2; else on the outer, 2a/(a+2).
    t.vStar = a < 2.0 ? 4.0 * (a + 1.0) / (3.0 * (a + 2.0)) : 2.0 * a / (a + 2.0);
    t.psiMax = std::pow(t.vStar, a) * kernelSlope<K>(t.vStar);
  } else {
    const auto psi = [a](double v) { return std::pow(v, a) * kernelSlope<K>(v); };
    constexpr int kSamples = 4096;
    const double dv = K::kSupport / kSamples;
    std::vector<double> y(kSamples);
    for (int i = 1; i < kSamples; ++i) y[i] = psi(i * dv);
    const int best = static_cast<int>(std::max_element(y.begin(), y.end()) - y.begin());
    const bool rising = std::is_sorted(y.begin(), y.begin() + best + 1);
    double lo = (best - 1) * dv, hi = (best + 1) * dv;
    const double g = 0.5 * (std::sqrt(5.0) - 1.0);
    for (int it = 0; it < 100 && hi - lo > 1e-14; ++it) {
      const double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
      (psi(x1) < psi(x2) ? lo : hi) = psi(x1) < psi(x2) ? x1 : x2;
    }
    const double vStar = 0.5 * (lo + hi);
    t.psiMax = std::max(psi(vStar), y[best]) * (1.0 + 1e-9);
    t.vStar = rising ? vStar : 0.0;
  }
  return t;
}

// U(h_k) of probe p; powR[q] = r_q^(2−3γ).
template <class K>
double tailBoundOf(const SweepContext& c, std::size_t p, std::size_t k, const TailShape& t, const double* powR,
                   double totalMass) {
  const ProbeNeighbourhood& nb = c.geometry.probes[p];
  const double H = c.geometry.grid.h(k), ih = 1.0 / H;
  const double gamma = c.eos.gamma;
  const bool soft = gamma < 2.0;
  const Eigen::VectorXd& mass = c.particles.masses();
  const double* slab = c.pressure.a.data() + c.pressure.layout.index(k - k % kSweepBlock, 0) + k % kSweepBlock;
  const double ai = soft ? c.pressure.at(k, nb.row) : 0.0;
  const std::size_t split =
      static_cast<std::size_t>(std::lower_bound(nb.r.begin(), nb.r.end(), t.vStar * H) - nb.r.begin());
  // m_j (A_i + A_j) for γ < 2, m_j for γ ≥ 2 (the A bound is then the same for every particle)
  const auto weight = [&](std::size_t q) {
    const std::size_t j = nb.j[q];
    const double m = mass[static_cast<Eigen::Index>(j + c.geometry.base)];
    return soft ? m * (ai + slab[j * kSweepBlock]) : m;
  };
  double nearSum = 0.0, farSum = 0.0;
  for (std::size_t q = 0; q < split; ++q) nearSum += weight(q) * kernelSlope<K>(nb.r[q] * ih);
  for (std::size_t q = split; q < nb.j.size(); ++q) farSum += weight(q) * powR[q];
  const double sigma = K::kNorm, rhoTop = totalMass * (sigma * K::f(0.0));  // h³ ρ ≤ σ f(0) M
  const double pre = soft ? std::pow(H, 3.0 * gamma - 6.0) * sigma
                          : 2.0 * c.eos.K * std::pow(rhoTop, gamma - 2.0) * sigma;
  return pre * (std::pow(H, 2.0 - 3.0 * gamma) * nearSum + t.psiMax * farSum);
}

}  // namespace

TailShape tailShape(KernelKind kernel, double gamma) {
  return withKernel(kernel, [gamma]<class K>(K) { return tailShapeOf<K>(gamma); });
}

double tailBoundAt(const SweepContext& c, std::size_t p, std::size_t k, const TailShape& t, const double* powR,
                   double totalMass) {
  return withKernel(c.geometry.kernel, [&]<class K>(K) { return tailBoundOf<K>(c, p, k, t, powR, totalMass); });
}

}  // namespace sphx::detail
