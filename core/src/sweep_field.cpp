// The γ-dependent stages of the sweep: P/ρ², the field on and between grid values, curves and optima.
#include <algorithm>
#include <boost/math/tools/minima.hpp>
#include <boost/math/tools/roots.hpp>
#include <cmath>
#include <limits>
#include <numbers>
#include <tuple>

#include "sphx/sweep.hpp"

namespace sphx {

namespace {
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
// Brent's tolerance is 2^(1−bits) relative to h/h_k ≈ 1; converged to about 2.5× that: 6e-4 < 1e-3.
constexpr int kBrentBits = 13;
// The extension goes on until both minima lie this many grid values behind the last one evaluated.
constexpr std::size_t kInteriorMargin = 3;
}  // namespace

std::string optimumFlagNames(std::uint32_t flags) {
  std::string s;
  for (const auto& [bit, name] : {std::pair{kOptimumAtLowEdge, "low_edge"}, std::pair{kOptimumAtHighEdge, "high_edge"},
                                  std::pair{kOptimumUndefined, "undefined"}})
    if ((flags & bit) != 0U) s.append(s.empty() ? "" : "|").append(name);
  const std::uint32_t errors = flags & 0xffU;
  if (errors != 0U) s.append(s.empty() ? "" : "|").append(errorFlagNames(errors));
  return s.empty() ? "ok" : s;
}

PressureTable buildPressureTable(const DensityTable& rho, const SweepGeometry& geometry, const Polytrope& eos) {
  PressureTable t;
  t.n = rho.n;
  t.a.assign(rho.n * rho.k, kNan);
  const double e = eos.gamma - 2.0;
#pragma omp parallel for schedule(static)
  for (std::size_t j = 0; j < rho.n; ++j)
    for (std::size_t k = geometry.firstNeeded[j]; k < rho.k; ++k)
      t.a[k * rho.n + j] = eos.K * std::exp(e * rho.lnRhoAt(k, j));  // P/ρ² = K ρ^(γ−2)
  return t;
}

namespace {

// Σ_q (a_i + a_j) f'(r_q/h) m_j u_q over the neighbours q < end of a probe, with f' of eq. (2) written
// as its two polynomial pieces (q < split: r < h; then h ≤ r < 2h), so both loops are branch-free.
// Built for AVX-512, AVX2 and baseline x86-64, chosen at run time.
__attribute__((target_clones("avx512f", "avx2", "default"))) void pressureSum(
    const double* r, const double* mux, const double* muy, const double* muz, const ParticleId* j,
    const double* a, double ai, std::size_t split, std::size_t end, double ih, double out[3]) {
  double sx = 0.0, sy = 0.0, sz = 0.0;
  for (std::size_t q = 0; q < split; ++q) {
    const double v = r[q] * ih;
    const double w = (ai + a[j[q]]) * (v * (-3.0 + 2.25 * v));
    sx += w * mux[q];
    sy += w * muy[q];
    sz += w * muz[q];
  }
  for (std::size_t q = split; q < end; ++q) {
    const double t = 2.0 - r[q] * ih;
    const double w = (ai + a[j[q]]) * (-0.75 * t * t);
    sx += w * mux[q];
    sy += w * muy[q];
    sz += w * muz[q];
  }
  out[0] = sx;
  out[1] = sy;
  out[2] = sz;
}

}  // namespace

Vec3 sweepFieldOnGrid(const SweepContext& c, std::size_t p, std::size_t k) {
  const ProbeNeighbourhood& nb = c.geometry.probes[p];
  const double ih = 1.0 / c.geometry.grid.h(k);
  const double* a = &c.pressure.a[k * c.pressure.n];
  double s[3];
  pressureSum(nb.r.data(), nb.mux.data(), nb.muy.data(), nb.muz.data(), nb.j.data(), a, a[nb.id], nb.core[k],
              nb.inside[k], ih, s);
  // eq. (3): ∂W/∂r = f'(v)/(π h⁴)
  return (std::numbers::inv_pi * ih * ih * ih * ih) * Vec3(s[0], s[1], s[2]);
}

std::uint32_t sweepNeighbours(const SweepGeometry& g, std::size_t p, double h) {
  const ProbeNeighbourhood& nb = g.probes[p];
  const double s2 = (2.0 * h) * (2.0 * h);
  return static_cast<std::uint32_t>(std::lower_bound(nb.d2.begin(), nb.d2.end(), s2) - nb.d2.begin());
}

Vec3 sweepFieldAt(const SweepContext& c, std::size_t p, double h) {
  const HGrid& grid = c.geometry.grid;
  const std::size_t k = grid.cellOf(h);
  if (k == HGrid::npos) return Vec3::Constant(kNan);
  const ProbeNeighbourhood& nb = c.geometry.probes[p];
  // Cubic Hermite in t = ln h over [ln h_k, ln h_{k+1}], of width Δ = ln 2 / m.
  const double delta = std::numbers::ln2 / grid.perOctave();
  const double t = std::log(h / grid.h(k)) / delta;
  const double t2 = t * t, t3 = t2 * t;
  const double w00 = 2 * t3 - 3 * t2 + 1, w10 = (t3 - 2 * t2 + t) * delta, w01 = -2 * t3 + 3 * t2,
               w11 = (t3 - t2) * delta;
  const std::size_t n = c.density.n;
  const double* y0 = &c.density.lnRho[k * n];
  const double* y1 = &c.density.lnRho[(k + 1) * n];
  const double* s0 = &c.density.slope[k * n];
  const double* s1 = &c.density.slope[(k + 1) * n];
  const double e = c.eos.gamma - 2.0;
  const auto pOverRho2 = [&](std::size_t j) {
    return c.eos.K * std::exp(e * (w00 * y0[j] + w10 * s0[j] + w01 * y1[j] + w11 * s1[j]));
  };
  const double ih = 1.0 / h;
  const double scale = std::numbers::inv_pi * ih * ih * ih * ih;
  const double ai = pOverRho2(nb.id);
  const std::uint32_t inside = sweepNeighbours(c.geometry, p, h);
  Vec3 sum = Vec3::Zero();
  for (std::uint32_t q = 0; q < inside; ++q) {
    const double v = nb.r[q] * ih;
    const double fp = v < 1.0 ? v * (-3.0 + 2.25 * v) : -0.75 * (2.0 - v) * (2.0 - v);
    sum += ((ai + pOverRho2(nb.j[q])) * fp * scale) * Vec3(nb.mux[q], nb.muy[q], nb.muz[q]);
  }
  return sum;
}

std::vector<ProbeCurves> computeCurves(const SweepContext& c, const PlummerModel& model, const CancelCheck& cancelled) {
  CancelPoll poll(cancelled);
  const std::size_t probes = c.geometry.probes.size();
  const std::size_t total = c.geometry.grid.size();
  std::vector<ProbeCurves> out(probes);
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t p = 0; p < probes; ++p) {
    if (poll.stop()) continue;
    ProbeCurves& pc = out[p];
    pc.exact = exactPressureField(model, c.eos, c.particles.positions().col(c.geometry.probes[p].id));
    ErrorCurve& cv = pc.curve;
    for (auto* v : {&cv.eR, &cv.eMod, &cv.eDir, &cv.cosTheta}) v->reserve(total);
    std::size_t bestR = 0, bestM = 0;
    for (std::size_t k = 0; k < total; ++k) {
      if (k >= c.geometry.grid.mainSize() && k >= bestR + kInteriorMargin && k >= bestM + kInteriorMargin) break;
      const ErrorTerms t = decomposeError(pc.exact, sweepFieldOnGrid(c, p, k));
      cv.eR.push_back(t.eR);
      cv.eMod.push_back(t.eMod);
      cv.eDir.push_back(t.eDir);
      cv.cosTheta.push_back(t.cosTheta);
      cv.nNgb.push_back(c.geometry.probes[p].inside[k]);
      cv.flags.push_back(t.flags);
      // NaN compares false: an undefined value never becomes the best.
      if (!(cv.eR[bestR] <= t.eR) && !std::isnan(t.eR)) bestR = k;
      if (!(cv.eMod[bestM] <= t.eMod) && !std::isnan(t.eMod)) bestM = k;
      cv.computed = k + 1;
    }
  }
  poll.finish();
  return out;
}

namespace {

Optimum refine(const SweepContext& c, std::size_t p, const ProbeCurves& pc, const std::vector<double>& values,
               double ErrorTerms::*objective) {
  Optimum o;
  const std::size_t n = pc.curve.computed;
  std::size_t best = n;
  for (std::size_t k = 0; k < n; ++k)
    if (!std::isnan(values[k]) && (best == n || values[k] < values[best])) best = k;
  if (best == n) {  // nothing defined anywhere: the errors and h stay NaN, and the flags say why
    o.errors = ErrorTerms{kNan, kNan, kNan, kNan, pc.exact.norm() == 0.0 ? kExactZero : kNonFinite};
    o.flags = kOptimumUndefined | o.errors.flags;
    return o;
  }
  const HGrid& grid = c.geometry.grid;
  double h = grid.h(best);
  if (best == 0) o.flags |= kOptimumAtLowEdge;
  if (best + 1 == n && n == grid.size()) o.flags |= kOptimumAtHighEdge;
  if (best > 0 && best + 1 < grid.size()) {
    const double h0 = grid.h(best);
    const double lo = grid.h(best - 1) / h0;
    // The upper end stays a hair inside the last grid cell, where interpolation is defined.
    const double hi = std::min(grid.h(best + 1), std::nextafter(grid.h(grid.size() - 1), 0.0)) / h0;
    bool found = false;
    if (objective == &ErrorTerms::eMod && pc.exact.norm() > 0.0) {
      // E_mod = |σ| with σ(h) = (|e| − |a(h)|)/|e|: where σ changes sign the minimum is its root, a kink
      // that Brent's parabolas approach slowly; a bracketing root finder gets it in a few steps.
      const double ne = pc.exact.norm();
      const auto sigma = [&](double s) { return (ne - sweepFieldAt(c, p, s * h0).norm()) / ne; };
      const double sLo = sigma(lo), sMid = (ne - sweepFieldOnGrid(c, p, best).norm()) / ne, sHi = sigma(hi);
      for (const auto& [a, b, fa, fb] : {std::tuple{lo, 1.0, sLo, sMid}, std::tuple{1.0, hi, sMid, sHi}}) {
        if (found || !(fa * fb < 0.0)) continue;
        std::uintmax_t iterations = 50;
        const auto [r0, r1] = boost::math::tools::toms748_solve(
            sigma, a, b, fa, fb, boost::math::tools::eps_tolerance<double>(kBrentBits + 4), iterations);
        const double root = std::fabs(sigma(r0)) <= std::fabs(sigma(r1)) ? r0 : r1;
        if (std::fabs(sigma(root)) < values[best]) h = root * h0;
        found = true;
      }
    }
    if (!found) {
      const auto f = [&](double s) {
        const double v = decomposeError(pc.exact, sweepFieldAt(c, p, s * h0)).*objective;
        return std::isnan(v) ? std::numeric_limits<double>::infinity() : v;
      };
      const auto [s, value] = boost::math::tools::brent_find_minima(f, lo, hi, kBrentBits);
      if (value < values[best]) h = s * h0;
    }
  }
  o.h = h;
  o.errors = decomposeError(pc.exact, h == grid.h(best) ? sweepFieldOnGrid(c, p, best) : sweepFieldAt(c, p, h));
  o.nNgb = sweepNeighbours(c.geometry, p, h);
  o.flags |= o.errors.flags;
  return o;
}

}  // namespace

std::vector<ProbeOptima> findOptima(const SweepContext& c, const std::vector<ProbeCurves>& curves,
                                    const CancelCheck& cancelled) {
  CancelPoll poll(cancelled);
  std::vector<ProbeOptima> out(curves.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t p = 0; p < curves.size(); ++p) {
    if (poll.stop()) continue;
    out[p].byEr = refine(c, p, curves[p], curves[p].curve.eR, &ErrorTerms::eR);
    out[p].byEmod = refine(c, p, curves[p], curves[p].curve.eMod, &ErrorTerms::eMod);
  }
  poll.finish();
  return out;
}

DoubleKernelEstimate doubleKernelAt(const SweepContext& c, std::size_t p, const Vec3& exact, double hMod,
                                    double hDir) {
  DoubleKernelEstimate d;
  d.hMod = hMod;
  d.hDir = hDir;
  d.field = combineDoubleKernel(sweepFieldAt(c, p, hMod), sweepFieldAt(c, p, hDir));
  d.errors = decomposeError(exact, d.field);
  d.nNgbMod = sweepNeighbours(c.geometry, p, hMod);
  d.nNgbDir = sweepNeighbours(c.geometry, p, hDir);
  return d;
}

}  // namespace sphx
