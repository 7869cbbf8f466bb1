#include "sphx/cancel.hpp"
#include "sphx/smoothing.hpp"

#include "sphx/kernel.hpp"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace sphx {

namespace {
// Up to this many points a direct k-nearest search is the faster way to the count-th neighbour.
constexpr std::size_t kDirectNearest = 128;
}  // namespace

void checkEtaRule(double eta, std::size_t n, KernelKind kernel) {
  const KernelConstants c = kernelConstants(kernel);
  if (!std::isfinite(eta) || !(c.invNorm * eta * eta * eta > c.f0)) {
    char lowest[32];
    std::snprintf(lowest, sizeof lowest, "%.3f", std::cbrt(c.f0 / c.invNorm));
    throw std::invalid_argument("eta must be a finite number above " +
                                std::string(kernel == KernelKind::M4 ? "pi^(-1/3) = " : "(sigma f(0))^(1/3) = ") +
                                lowest + (kernel == KernelKind::M4 ? "" : " for the kernel " + kernelName(kernel)) +
                                ", got " + std::to_string(eta));
  }
  if (n < 3) throw std::invalid_argument("the eta rule needs at least 3 particles");
}

void addEtaTerm(double r, double m, double h, double& S, double& D, KernelKind kernel) {
  if (kernel != KernelKind::M4) {
    withKernel(kernel, [&]<class K>(K) {
      if (!(r < K::kSupport * h)) return;
      const double v = r / h;
      S += m * K::template f<double>(v);
      D += m * v * K::template fPrime<double>(v);
    });
    return;
  }
  if (!(r < 2.0 * h)) return;
  const double pih3 = std::numbers::pi * h * h * h;
  const KernelValue kv = CubicSpline::evaluate(r, h);
  S += m * kv.w * pih3;         // W = f/(π h³)
  D += m * r * kv.dwdr * pih3;  // ∂W/∂r = f'/(π h⁴), so v f' = r ∂W/∂r π h³
}

std::string noEtaRootMessage(long long particle) {
  return "the eta rule has no h for particle " + std::to_string(particle) +
         ": the mass coincident with it (itself included) outweighs pi m eta^3 at every h";
}

std::string etaTooMassiveMessage(long long particle, KernelKind kernel) {
  return "the eta rule has no h for particle " + std::to_string(particle) +
         (kernel == KernelKind::M4 ? std::string(": pi m eta^3 is not below the total mass")
                                   : ": m eta^3/sigma is not below f(0) times the total mass (kernel " +
                                         kernelName(kernel) + ")");
}

std::size_t etaNeighbourCount(double eta, std::size_t n, KernelKind kernel) {
  const double z = kernelConstants(kernel).support;
  const double c = 4.0 * std::numbers::pi / 3.0 * (z * z * z) * eta * eta * eta;
  return static_cast<std::size_t>(std::clamp(std::round(c), 1.0, static_cast<double>(n - 2)));
}

void checkSmoothingRule(const SmoothingRule& rule, std::size_t n, KernelKind kernel) {
  if (const auto* e = std::get_if<EtaRule>(&rule)) {
    checkEtaRule(e->eta, n, kernel);
    return;
  }
  if (const auto* u = std::get_if<UniformH>(&rule)) {
    if (!(u->h > 0.0) || !std::isfinite(u->h))
      throw std::invalid_argument("h must be a finite number > 0, got " + std::to_string(u->h));
    return;
  }
  const auto count = std::get<FixedNeighbours>(rule).count;
  if (count == 0) throw std::invalid_argument("the neighbour count must be at least 1");
  if (n < 2 || count >= n - 1)
    throw std::invalid_argument("the neighbour count (" + std::to_string(count) +
                                ") must be less than N - 1 = " + std::to_string(n < 1 ? 0 : n - 1));
}

namespace {

// The η rule at the listed particles through the k-d tree: from the h of etaNeighbourCount neighbours,
// solveEtaRule over the particles within a reach of 1.25 ζh (2.5 h for M4), grown while the root lies
// beyond it.
std::vector<double> etaLengths(const NeighbourIndex& index, double eta, const Eigen::VectorXd& m,
                               const IdList& which, KernelKind kernel) {
  const KernelConstants kc = kernelConstants(kernel);
  std::vector<double> h = smoothingLengths(index, FixedNeighbours{etaNeighbourCount(eta, index.size(), kernel)},
                                           which, nullptr, kernel);
  const double total = m.sum() * kc.f0;  // S(h → ∞) = f(0) M
  const PositionsView pts = index.points();
  std::atomic<long long> impossible{-1}, coincident{-1};
  LoopErrors errors;
#pragma omp parallel
  {
    std::vector<Neighbour> nb;
#pragma omp for schedule(dynamic, 16)
    for (std::size_t k = 0; k < which.size(); ++k) {
      if (errors.failed()) continue;
      errors.capture([&] {
        const double target = kc.invNorm * m[which[k]] * eta * eta * eta;
        if (!(target < total)) {
          impossible.store(static_cast<long long>(which[k]));
          return;
        }
        const Vec3 centre = pts.col(which[k]);
        for (double reach = 1.25 * kc.support * h[k];; reach *= 1.6) {
          index.withinRadius(centre, reach, nb);
          const bool everything = nb.size() == index.size();
          const double root = solveEtaRule(target, h[k], [&](double hh, double& S, double& D) {
            if (!everything && !(kc.support * hh < reach)) return false;
            S = D = 0.0;
            for (const Neighbour& n : nb) addEtaTerm(std::sqrt(n.dist2), m[n.index], hh, S, D, kernel);
            return true;
          });
          if (std::isnan(root)) {
            coincident.store(static_cast<long long>(which[k]));
            break;
          }
          if (root > 0.0) {
            h[k] = root;
            break;
          }
        }
      });
    }
  }
  errors.rethrow();
  if (impossible.load() >= 0)
    throw std::invalid_argument(etaTooMassiveMessage(impossible.load(), kernel));
  if (coincident.load() >= 0) throw std::invalid_argument(noEtaRootMessage(coincident.load()));
  return h;
}

}  // namespace

std::vector<double> smoothingLengths(const NeighbourIndex& index, const SmoothingRule& rule,
                                     const IdList& which, const Eigen::VectorXd* masses, KernelKind kernel) {
  checkSmoothingRule(rule, index.size(), kernel);
  std::vector<double> h(which.size());
  if (const auto* u = std::get_if<UniformH>(&rule)) {
    std::fill(h.begin(), h.end(), u->h);
    return h;
  }
  if (const auto* e = std::get_if<EtaRule>(&rule)) {
    if (masses == nullptr) throw std::invalid_argument("the eta rule needs the particles' masses");
    return etaLengths(index, e->eta, *masses, which, kernel);
  }
  const std::size_t count = std::get<FixedNeighbours>(rule).count;
  const double support = kernelConstants(kernel).support;
  const PositionsView pts = index.points();
  std::atomic<long long> degenerate{-1};
  LoopErrors errors;
#pragma omp parallel
  {
    std::vector<Neighbour> nb;
    std::vector<double> d2;
#pragma omp for schedule(dynamic, 64)
    for (std::size_t k = 0; k < which.size(); ++k) {
      if (errors.failed()) continue;
      errors.capture([&] {
        const Vec3 centre = pts.col(which[k]);
        d2.clear();
        if (count + 2 <= kDirectNearest) {
          index.nearest(centre, count + 2, nb);
          for (const Neighbour& n : nb) d2.push_back(n.dist2);
        } else {
          // A kd-tree k-nearest search costs O(k) per candidate for large k; a radius search that is
          // sure to hold count + 2 points, then a partial selection, is O(N_n). The first radius is
          // scaled from the kDirectNearest-th distance by the cube root of the wanted count.
          index.nearest(centre, kDirectNearest, nb);
          double radius = std::sqrt(nb.back().dist2) *
                          std::cbrt(static_cast<double>(count + 2) / static_cast<double>(kDirectNearest)) * 1.1;
          if (!(radius > 0.0)) radius = 1e-300;
          for (;; radius *= 1.5) {
            index.withinRadius(centre, radius, nb);
            if (nb.size() >= count + 2) break;
          }
          for (const Neighbour& n : nb) d2.push_back(n.dist2);
          std::nth_element(d2.begin(), d2.begin() + static_cast<std::ptrdiff_t>(count), d2.end());
          std::nth_element(d2.begin() + static_cast<std::ptrdiff_t>(count) + 1,
                           d2.begin() + static_cast<std::ptrdiff_t>(count) + 1, d2.end());
        }
        // Sorted distances include the particle itself at 0, so entry `count` is the count-th other.
        const double inner = std::sqrt(d2[count]);
        const double outer = std::sqrt(d2[count + 1]);
        h[k] = hForNeighbourCount(inner, outer, support);
        if (!(h[k] > 0.0)) degenerate.store(static_cast<long long>(which[k]));
      });
    }
  }
  errors.rethrow();
  if (degenerate.load() >= 0)
    throw std::invalid_argument("cannot choose h for " + std::to_string(count) +
                                " neighbours: more than " + std::to_string(count + 1) +
                                " particles coincide at particle " + std::to_string(degenerate.load()));
  return h;
}

}  // namespace sphx
