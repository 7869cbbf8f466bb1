#include "sphx/smoothing.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>
#include <string>

namespace sphx {

namespace {
// Up to this many points a direct k-nearest search is the faster way to the count-th neighbour.
constexpr std::size_t kDirectNearest = 128;
}  // namespace

void checkSmoothingRule(const SmoothingRule& rule, std::size_t n) {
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

std::vector<double> smoothingLengths(const NeighbourIndex& index, const SmoothingRule& rule,
                                     const IdList& which) {
  checkSmoothingRule(rule, index.size());
  std::vector<double> h(which.size());
  if (const auto* u = std::get_if<UniformH>(&rule)) {
    std::fill(h.begin(), h.end(), u->h);
    return h;
  }
  const std::size_t count = std::get<FixedNeighbours>(rule).count;
  const Positions& pts = index.points();
  std::atomic<long long> degenerate{-1};
#pragma omp parallel
  {
    std::vector<Neighbour> nb;
    std::vector<double> d2;
#pragma omp for schedule(dynamic, 64)
    for (std::size_t k = 0; k < which.size(); ++k) {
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
      h[k] = hForNeighbourCount(inner, outer);
      if (!(h[k] > 0.0)) degenerate.store(static_cast<long long>(which[k]));
    }
  }
  if (degenerate.load() >= 0)
    throw std::invalid_argument("cannot choose h for " + std::to_string(count) +
                                " neighbours: more than " + std::to_string(count + 1) +
                                " particles coincide at particle " + std::to_string(degenerate.load()));
  return h;
}

}  // namespace sphx
