#include "sphx/stability.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "sphx/errors.hpp"
#include "sphx/sampler.hpp"

namespace sphx {

namespace {

using LVec = Eigen::Matrix<long double, 3, 1>;

// Neumaier's compensated sum, one component.
struct Compensated {
  double sum = 0.0, carry = 0.0;
  void add(double x) {
    const double t = sum + x;
    carry += std::abs(sum) >= std::abs(x) ? (sum - t) + x : (x - t) + sum;
    sum = t;
  }
  double value() const { return sum + carry; }
};

// eq. (4) with the self term over the particles within the support ζh of x_j, from one neighbour search:
// in double as the estimators compute it, and in long double from the same positions.
struct Densities {
  double d;
  long double l;
};
template <class Kernel>
Densities densityAt(const ParticleSet& ps, ParticleId j, double h, std::vector<Neighbour>& nb) {
  const PositionsView x = ps.positions();
  const Vec3 xj = x.col(static_cast<Eigen::Index>(j));
  ps.index().withinRadius(xj, Kernel::kSupport * h, nb);
  Densities rho{0.0, 0.0L};
  for (const Neighbour& k : nb) {
    const Vec3 xk = x.col(static_cast<Eigen::Index>(k.index));
    const double m = ps.masses()[k.index];
    rho.d += m * Kernel::evaluate((xj - xk).norm(), h).w;
    const LVec dl = xj.cast<long double>() - xk.cast<long double>();
    rho.l += static_cast<long double>(m) *
             Kernel::template evaluateAs<long double>(std::sqrt(dl.squaredNorm()), static_cast<long double>(h))[0];
  }
  return rho;
}

double relative(const Vec3& v, const LVec& ref) {
  const long double n = ref.norm();
  const long double d = (v.cast<long double>() - ref).norm();
  if (n == 0) return static_cast<double>(d);  // both 0 (no neighbours): 0
  return static_cast<double>(d / n);
}

template <class Kernel>
PrecisionCheck checkPrecisionWith(const ParticleSet& ps, const Polytrope& eos, const PlummerModel& model, double h,
                                  ParticleId id) {
  if (id >= ps.size()) throw std::invalid_argument("checkPrecision: particle id out of range");
  if (!(h > 0.0) || !std::isfinite(h)) throw std::invalid_argument("checkPrecision: h must be > 0");
  const PositionsView x = ps.positions();
  const Vec3 xi = x.col(static_cast<Eigen::Index>(id));
  std::vector<Neighbour> nb, scratch;
  ps.index().withinRadius(xi, Kernel::kSupport * h, nb);
  const auto aD = [&](double rho) { return eos.K * std::pow(rho, eos.gamma - 2.0); };
  const auto aL = [&](long double rho) { return static_cast<long double>(eos.K) * std::pow(rho, static_cast<long double>(eos.gamma) - 2.0L); };
  const Densities rhoI = densityAt<Kernel>(ps, id, h, scratch);
  Vec3 naive = Vec3::Zero();
  std::array<Compensated, 3> comp{};
  LVec ref = LVec::Zero();
  long double absSum = 0;
  PrecisionCheck out;
  out.id = id;
  out.r = xi.norm();
  for (const Neighbour& j : nb) {
    if (j.index == id) continue;
    ++out.nNgb;
    const Vec3 d = xi - x.col(static_cast<Eigen::Index>(j.index));
    const double r = d.norm();
    if (r == 0.0) continue;  // coincident: ∇W(0) = 0
    const double m = ps.masses()[j.index];
    // eq. (3): m_j (P_i/ρ_i² + P_j/ρ_j²) ∂W/∂r (x_i − x_j)/r, once in double and once in long double.
    const Densities rhoJ = densityAt<Kernel>(ps, j.index, h, scratch);
    const Vec3 t = (m * (aD(rhoI.d) + aD(rhoJ.d)) * Kernel::evaluate(r, h).dwdr / r) * d;
    naive += t;
    for (int c = 0; c < 3; ++c) comp[static_cast<std::size_t>(c)].add(t[c]);
    const LVec dl = xi.cast<long double>() - x.col(static_cast<Eigen::Index>(j.index)).cast<long double>();
    const long double rl = std::sqrt(dl.squaredNorm());
    const LVec tl = (static_cast<long double>(m) * (aL(rhoI.l) + aL(rhoJ.l)) *
                     Kernel::template evaluateAs<long double>(rl, static_cast<long double>(h))[1] / rl) * dl;
    ref += tl;
    absSum += tl.norm();
  }
  const Vec3 compensated(comp[0].value(), comp[1].value(), comp[2].value());
  const FieldEstimate est = sphPressureField(ps, eos, UniformH{h}, IdList{id}, kernelKindOf<Kernel>());
  const Vec3 production = est.field.col(0);
  out.condition = ref.norm() > 0 ? static_cast<double>(absSum / ref.norm()) : (absSum > 0 ? std::numeric_limits<double>::infinity() : 1.0);
  out.relNaive = relative(naive, ref);
  out.relCompensated = relative(compensated, ref);
  out.relEstimator = relative(production, ref);
  const Vec3 exact = exactPressureField(model, eos, xi);
  const ErrorTerms e = decomposeError(exact, production);
  out.flags = e.flags;
  out.sphOverExact = exact.norm() > 0.0 ? production.norm() / exact.norm() : std::nan("");
  const bool numbersFinite = production.allFinite() && std::isfinite(out.relEstimator);
  const bool errorsFiniteOrFlagged =
      (std::isfinite(e.eR) && std::isfinite(e.eMod) && std::isfinite(e.eDir)) || e.flags != kErrorOk;
  out.finite = numbersFinite && errorsFiniteOrFlagged;
  return out;
}

}  // namespace

PrecisionCheck checkPrecision(const ParticleSet& ps, const Polytrope& eos, const PlummerModel& model, double h,
                              ParticleId id, KernelKind kernel) {
  return withKernel(kernel, [&]<class K>(K) { return checkPrecisionWith<K>(ps, eos, model, h, id); });
}

StabilityResult runStabilityCase(const StabilityCase& c) {
  const PlummerModel model(c.rc);
  Positions x = samplePlummer(model, c.n, c.seed);
  if (c.particleAtCentre) x.col(0).setZero();
  if (c.coincident)
    for (Eigen::Index k = 1; k < std::min<Eigen::Index>(10, x.cols()); ++k) x.col(k) = x.col(0);
  if (c.outlier) x.col(x.cols() - 1) = Vec3(1000.0 * c.rc, 0.0, 0.0);
  const ParticleSet ps = ParticleSet::equalMass(std::move(x));
  const Polytrope eos{c.gamma, 1.0};
  const double h = c.hOverRc * c.rc;
  // The particle nearest the centre, the one nearest r = r_c, and the outermost.
  ParticleId inner = 0, middle = 0, outer = 0;
  double bestInner = INFINITY, bestMiddle = INFINITY, bestOuter = -1.0;
  for (Eigen::Index k = 0; k < ps.positions().cols(); ++k) {
    const double r = ps.positions().col(k).norm();
    const auto id = static_cast<ParticleId>(k);
    if (r < bestInner) bestInner = r, inner = id;
    if (std::abs(r - c.rc) < bestMiddle) bestMiddle = std::abs(r - c.rc), middle = id;
    if (r > bestOuter) bestOuter = r, outer = id;
  }
  StabilityResult res;
  res.c = c;
  for (const ParticleId id : {inner, middle, outer}) {
    const PrecisionCheck p = checkPrecision(ps, eos, model, h, id, c.kernel);
    res.allFiniteOrFlagged = res.allFiniteOrFlagged && p.finite;
    res.worstRelEstimator = std::max(res.worstRelEstimator, p.relEstimator);
    res.worstRelNaive = std::max(res.worstRelNaive, p.relNaive);
    res.worstRelCompensated = std::max(res.worstRelCompensated, p.relCompensated);
    res.probes.push_back(p);
  }
  res.centreCondition = res.probes.front().condition;
  res.limitRatio = res.probes[1].sphOverExact;
  return res;
}

std::vector<StabilityCase> stabilityGrid(bool quick) {
  const std::size_t n = quick ? 3000 : 10000;
  const std::size_t nInf = quick ? 1000 : 2000;  // h → ∞ makes every pair a neighbour: O(N²) in long double
  std::vector<StabilityCase> g;
  auto add = [&](StabilityCase c) { g.push_back(std::move(c)); };
  auto text = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return std::string(buf);
  };
  for (const double rc : {0.01, 0.1, 0.25, 1.0, 10.0}) add({"r_c = " + text(rc), n, rc});
  for (const double gm : {1.0001, 7.0 / 5.0, 2.0, 3.0, 5.0, 0.5, 0.3}) add({"gamma = " + text(gm), n, 0.25, gm});
  // N from 10² to 10⁶, with h shrinking as N^(−1/3) so the neighbour count stays put.
  std::vector<std::size_t> ns = {100, 1000, 100000};
  if (!quick) ns.push_back(1000000);
  for (const std::size_t nn : ns)
    add({"N = " + std::to_string(nn), nn, 0.25, 5.0 / 3.0, 0.2 * std::cbrt(10000.0 / static_cast<double>(nn))});
  add({"h -> 0 (no neighbours)", n, 0.25, 5.0 / 3.0, 1e-7});
  add({"h -> infinity", nInf, 0.25, 5.0 / 3.0, 1e4});
  add({"h -> infinity, gamma = 0.5", nInf, 0.25, 0.5, 1e4});
  add({"h -> infinity, gamma = 0.3", nInf, 0.25, 0.3, 1e4});
  StabilityCase centre{"a particle exactly at the centre", n};
  centre.particleAtCentre = true;
  add(centre);
  StabilityCase same{"coincident particles (10 on one point)", n};
  same.coincident = true;
  add(same);
  StabilityCase far{"an outlier at r = 1000 r_c", n};
  far.outlier = true;
  add(far);
  return g;
}

}  // namespace sphx
