// The tail bound of the sweep's curves (README "The global optimum"), for every kernel.
#include <algorithm>
#include <cmath>
#include <type_traits>
#include <vector>
#include <Eigen/Geometry>

#include "sphx/kernel.hpp"
#include "sweep_internal.hpp"
#include "sweep_slopes.hpp"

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

// To the end of the unit, where the slopes' templates are instantiated (sweep_slopes.hpp on -Wpsabi).
#pragma GCC diagnostic ignored "-Wpsabi"
// TailSums over every neighbour of `nb`: with b_q = nearScale·|f'(r_q/H)| for q < split and
// farScale·r_q^(2−3γ) from split on, times A_i + A_j where `slab` is given (γ < 2; the column of h_k in its
// block's slab, a particle's value kSweepBlock apart), and x_q,a = μ_q·w_a for the axes w (row by row),
// the sums Σ_q b_q |x_q,a| and Σ_q b_q x_q,a of each axis in turn. Lane l of each 8-lane vector adds the
// terms q ≡ l (mod 8) in the order of q, the lanes added in order at the end, on every ISA. Built for
// AVX-512, AVX2 and baseline x86-64.
__attribute__((target_clones("avx512f", "avx2", "default"))) void tailBlock(
    KernelKind kernel, const ProbeNeighbourhood& nb, const double* powR, const double* slab, double ai, double ih,
    std::size_t split, double nearScale, double farScale, const double w[9], double out[6]) {
  Block acc[6] = {};
  Block lane;
  for (std::size_t l = 0; l < kSweepBlock; ++l) lane[l] = static_cast<double>(l);
  const std::size_t end = nb.j.size();
  const double splitAt = static_cast<double>(split);
  withSlope(kernel, [&](auto slope) {
    Block r = {}, pw = {}, aj = {}, mx = {}, my = {}, mz = {};
    for (std::size_t q = 0; q < end; q += kSweepBlock) {
      if (q + kSweepBlock <= end) {
        __builtin_memcpy(&r, &nb.r[q], sizeof r);
        __builtin_memcpy(&pw, &powR[q], sizeof pw);
        __builtin_memcpy(&mx, &nb.mux[q], sizeof mx);
        __builtin_memcpy(&my, &nb.muy[q], sizeof my);
        __builtin_memcpy(&mz, &nb.muz[q], sizeof mz);
        if (slab != nullptr)
          for (std::size_t l = 0; l < kSweepBlock; ++l) aj[l] = slab[static_cast<std::size_t>(nb.j[q + l]) * kSweepBlock];
      } else {  // the last terms; an unused lane has r = 0 (f' = 0), no power and no weight
        for (std::size_t l = 0; l < kSweepBlock; ++l) {
          const bool used = q + l < end;
          r[l] = used ? nb.r[q + l] : 0.0;
          pw[l] = used ? powR[q + l] : 0.0;
          mx[l] = used ? nb.mux[q + l] : 0.0;
          my[l] = used ? nb.muy[q + l] : 0.0;
          mz[l] = used ? nb.muz[q + l] : 0.0;
          aj[l] = used && slab != nullptr ? slab[static_cast<std::size_t>(nb.j[q + l]) * kSweepBlock] : 0.0;
        }
      }
      const Block v = r * ih;
      const Block nearB = -nearScale * slope.fp(v, v < 1.0), farB = farScale * pw;
      Block b = lane + static_cast<double>(q) < splitAt ? nearB : farB;
      if (slab != nullptr) b = b * (ai + aj);
      for (int a = 0; a < 3; ++a) {
        const Block x = mx * w[3 * a] + my * w[3 * a + 1] + mz * w[3 * a + 2];
        acc[2 * a] += b * (x < 0.0 ? -x : x);
        acc[2 * a + 1] += b * x;
      }
    }
  });
  for (int i = 0; i < 6; ++i) {
    out[i] = 0.0;
    for (std::size_t l = 0; l < kSweepBlock; ++l) out[i] += acc[i][l];
  }
}

// The TailSums of probe p at h_k (from which S± = (Σ b|x| ± Σ b x)/2); powR[q] = r_q^(2−3γ).
template <class K>
TailSums tailSumsOf(const SweepContext& c, std::size_t p, std::size_t k, const TailShape& t, const double* powR,
                    double totalMass, const Vec3& along) {
  const ProbeNeighbourhood& nb = c.geometry.probes[p];
  const double H = c.geometry.grid.h(k), ih = 1.0 / H;
  const double gamma = c.eos.gamma;
  const bool soft = gamma < 2.0;
  const double* slab = c.pressure.a.data() + c.pressure.layout.index(k - k % kSweepBlock, 0) + k % kSweepBlock;
  const double ai = soft ? c.pressure.at(k, nb.row) : 0.0;
  const std::size_t split =
      static_cast<std::size_t>(std::lower_bound(nb.r.begin(), nb.r.end(), t.vStar * H) - nb.r.begin());
  const double sigma = K::kNorm, rhoTop = totalMass * (sigma * K::f(0.0));  // h³ ρ ≤ σ f(0) M
  const double pre = soft ? std::pow(H, 3.0 * gamma - 6.0) * sigma
                          : 2.0 * c.eos.K * std::pow(rhoTop, gamma - 2.0) * sigma;
  const double nearScale = pre * std::pow(H, 2.0 - 3.0 * gamma), farScale = pre * t.psiMax;
  const Vec3 w0 = along, w1 = w0.unitOrthogonal(), w2 = w0.cross(w1);
  const double w[9] = {w0.x(), w0.y(), w0.z(), w1.x(), w1.y(), w1.z(), w2.x(), w2.y(), w2.z()};
  TailSums out;
  tailBlock(c.geometry.kernel, nb, powR, soft ? slab : nullptr, ai, ih, split, nearScale, farScale, w, out.s);
  return out;
}

}  // namespace

TailShape tailShape(KernelKind kernel, double gamma) {
  return withKernel(kernel, [gamma]<class K>(K) { return tailShapeOf<K>(gamma); });
}

TailSums tailSumsAt(const SweepContext& c, std::size_t p, std::size_t k, const TailShape& t, const double* powR,
                    double totalMass, const Vec3& along) {
  return withKernel(c.geometry.kernel,
                    [&]<class K>(K) { return tailSumsOf<K>(c, p, k, t, powR, totalMass, along); });
}

double tailBound(const TailSums& s) {
  double u2 = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double m = 0.5 * (s.s[2 * a] + std::fabs(s.s[2 * a + 1]));  // max(S⁺, S⁻) = (Σ b|x| + |Σ b x|)/2
    u2 += m * m;
  }
  return std::sqrt(u2);
}

}  // namespace sphx::detail
