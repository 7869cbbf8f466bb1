// h for a neighbour count (usual SPH): each particle's (count+1)-th nearest other, found bucket by
// bucket among the particles within reach, and the whole field summed over the neighbour lists.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <stdexcept>
#include <string>

#include "field_engine_internal.hpp"
#include "sphx/field_engine.hpp"

namespace sphx {

using engine::inOriginalOrder;
using engine::splineF;
using engine::splineGOverV;
using engine::toOriginalOrder;

namespace {

// How many of d2[0..n) lie below cut.
__attribute__((target_clones("avx512f", "avx2", "arch=x86-64-v2", "default"))) std::size_t countBelow(
    const double* __restrict d2, std::size_t n, double cut) {
  std::size_t k = 0;
  for (std::size_t j = 0; j < n; ++j) k += d2[j] < cut ? 1 : 0;
  return k;
}

__attribute__((target_clones("avx512f", "avx2", "arch=x86-64-v2", "default"))) void squaredDistances(
    double xi, double yi, double zi, const double* __restrict x, const double* __restrict y,
    const double* __restrict z, std::size_t n, double* __restrict d2) {
  for (std::size_t j = 0; j < n; ++j) {
    const double dx = xi - x[j], dy = yi - y[j], dz = zi - z[j];
    d2[j] = dx * dx + dy * dy + dz * dz;
  }
}

// Each particle's others within its support 2h, sorted by curve index: the neighbour lists of usual SPH.
struct NeighbourLists {
  std::size_t stride = 0;            // count: no particle has more neighbours than that
  std::vector<std::uint32_t> ids;    // particle s's list: ids[s·stride …], len[s] of them
  std::vector<std::uint32_t> len;
  std::vector<double> kernelSum;     // Σ_j m_j f(r_sj/h_s) over the list and s itself, f of eq. (2)
};

// h for `count` neighbours of every particle (curve order) and, if `lists` is given, those neighbours.
std::vector<double> knn(const BucketTree& tree, std::size_t count, NeighbourLists* lists) {
  const std::size_t n = tree.size();
  if (count == 0 || n < 2 || count >= n - 1)
    throw std::invalid_argument("the neighbour count (" + std::to_string(count) + ") must be between 1 and N - 2");
  const auto& nodes = tree.nodes();
  const auto& buckets = tree.buckets();
  std::vector<double> hSorted(n);
  if (lists != nullptr) {
    lists->stride = count;
    lists->ids.resize(n * count);
    lists->len.assign(n, 0);
    lists->kernelSum.resize(n);
  }
  std::atomic<long long> degenerate{-1};
  const auto& root = nodes[0];
  double rootSize = 0.0;
  for (int k = 0; k < 3; ++k) rootSize = std::max(rootSize, root.max[k] - root.min[k]);
  const double minReach = std::max(rootSize, 1e-300) * 1e-6;
#pragma omp parallel
  {
    std::vector<std::uint32_t> ranges, cidx, pending, again;
    std::vector<double> cx, cy, cz, d2;
    std::vector<double> keptD2;
    std::vector<std::uint32_t> keptAt;
    double guess2 = 0.0;  // the (count+1)-th distance² of the previous particle (along the curve): a first cut
    double bucketMax2 = 0.0, lastBucketMax2 = 0.0;  // the largest such value in this and the last bucket
#pragma omp for schedule(dynamic, 4)
    for (std::size_t b = 0; b < buckets.size(); ++b) {
      const auto& node = nodes[static_cast<std::size_t>(buckets[b])];
      double diag2 = 0.0, volume = 1.0;
      for (int k = 0; k < 3; ++k) {
        const double e = node.max[k] - node.min[k];
        diag2 += e * e;
        volume *= std::max(e, 1e-300);
      }
      const double density = static_cast<double>(node.hi - node.lo) / volume;
      // A particle inside the box finds its neighbours within `reach` of the box, so the first reach is
      // the largest (count+1)-th neighbour distance in the previous bucket along the curve (a close
      // guess, with 10 % to spare) or, for a thread's first bucket, the radius holding count + 2
      // particles at the bucket's own density plus its size. A reach too short only costs one more try.
      lastBucketMax2 = bucketMax2 > 0.0 ? bucketMax2 : lastBucketMax2;
      bucketMax2 = 0.0;
      double reach = lastBucketMax2 > 0.0 ? 1.1 * std::sqrt(lastBucketMax2)
                                  : std::cbrt(3.0 * static_cast<double>(count + 2) / (4.0 * std::numbers::pi * density)) +
                                        std::sqrt(diag2);
      if (!(reach > minReach) || !std::isfinite(reach)) reach = minReach;  // one particle, or coincident ones
      pending.resize(node.hi - node.lo);
      std::iota(pending.begin(), pending.end(), node.lo);
      bool grown = false;
      while (!pending.empty()) {
        // Every particle within reach of the bucket's box, gathered once for the whole bucket.
        tree.rangesNear(buckets[b], reach, ranges);
        std::size_t c = 0;
        for (std::size_t r = 0; r < ranges.size(); r += 2) c += ranges[r + 1] - ranges[r];
        // A first reach carried over from a much sparser part of the curve would bring in far more
        // candidates than needed (each costs every particle of the bucket a distance and a compare):
        // shrink it until the candidates are a few times the count, before any is visited.
        const std::size_t plenty = 16 * (count + 2);
        if (!grown && c > plenty && reach > minReach) {
          const double excess = 0.5 * static_cast<double>(plenty) / static_cast<double>(c);
          reach = std::max(minReach, reach * std::clamp(std::cbrt(excess), 0.3, 0.9));
          continue;
        }
        cx.resize(c);
        cy.resize(c);
        cz.resize(c);
        cidx.resize(c);
        for (std::size_t r = 0, at = 0; r < ranges.size(); r += 2) {
          const std::uint32_t lo = ranges[r], len = ranges[r + 1] - lo;
          std::copy_n(tree.x().data() + lo, len, cx.data() + at);
          std::copy_n(tree.y().data() + lo, len, cy.data() + at);
          std::copy_n(tree.z().data() + lo, len, cz.data() + at);
          std::iota(cidx.data() + at, cidx.data() + at + len, lo);
          at += len;
        }
        d2.resize(c);
        again.clear();
        for (const std::uint32_t i : pending) {
          squaredDistances(tree.x()[i], tree.y()[i], tree.z()[i], cx.data(), cy.data(), cz.data(), c, d2.data());
          // A cut below which lie at least count + 2 values (the particle itself and count + 1 others),
          // found by counting alone: start a little above the previous particle's (count+1)-th distance
          // and widen by the r³ law, or narrow if far too many lie below (each costs the selection).
          const std::size_t want = count + 2;
          const double inf = std::numeric_limits<double>::infinity();
          double cut = guess2 > 0.0 ? 1.21 * guess2 : inf;
          std::size_t kept = countBelow(d2.data(), c, cut);
          for (int widen = 0; kept < want && widen < 4; ++widen) {
            const double short3 = static_cast<double>(want) / static_cast<double>(std::max<std::size_t>(kept, 1));
            cut *= std::max(1.21, 1.1 * std::cbrt(short3 * short3));
            kept = countBelow(d2.data(), c, cut);
          }
          if (kept < want) {
            cut = inf;
            kept = c;
          } else if (kept > want + want / 8 && cut < inf) {
            const double over3 = 1.06 * static_cast<double>(want) / static_cast<double>(kept);
            const double narrower = cut * std::cbrt(over3 * over3);
            const std::size_t fewer = countBelow(d2.data(), c, narrower);
            if (fewer >= want) {
              cut = narrower;
              kept = fewer;
            }
          }
          // The (count+1)-th other inside the reach: every particle within reach of the bucket's box was
          // visited, so none nearer to i can be missing.
          if (kept >= want) {
            // The values below the cut, in candidate order (so in curve order), by branch-free
            // compaction: every value is written, the cursor moves only for the kept ones.
            keptD2.resize(c + 1);
            keptAt.resize(c + 1);
            std::size_t q = 0;
            for (std::size_t k = 0; k < c; ++k) {
              keptD2[q] = d2[k];
              keptAt[q] = static_cast<std::uint32_t>(k);
              q += d2[k] < cut ? 1 : 0;
            }
            // Selected in place: the list below reads the distances through keptAt, still in order.
            const auto mid = keptD2.begin() + static_cast<std::ptrdiff_t>(count + 1);
            std::nth_element(keptD2.begin(), mid, keptD2.begin() + static_cast<std::ptrdiff_t>(q));
            const double outer2 = *mid;
            if (outer2 < reach * reach || c == n) {
              // Below position count+1 all values are smaller: the count-th is their largest.
              const double inner2 = *std::max_element(keptD2.begin(), mid);
              const double h = hForNeighbourCount(std::sqrt(inner2), std::sqrt(outer2));
              hSorted[i] = h;
              guess2 = outer2;
              bucketMax2 = std::max(bucketMax2, outer2);
              if (!(h > 0.0)) degenerate.store(static_cast<long long>(tree.order()[i]));
              if (lists != nullptr) {
                // The others within 2h: all among the count + 1 nearest (2h < the (count+1)-th distance),
                // taken in curve order, so the sums over them do not depend on the selection's order.
                // The density's kernel sum is taken on the way, from the distances at hand.
                const double support2 = (2.0 * h) * (2.0 * h);
                const double ih = 1.0 / h;
                const double* mass = tree.m().data();
                std::uint32_t* out = &lists->ids[static_cast<std::size_t>(i) * count];
                std::uint32_t m = 0;
                double sum = mass[i];  // the self term, f(0) = 1
                for (std::size_t k = 0; k < q; ++k) {
                  const std::uint32_t j = cidx[keptAt[k]];
                  const double dj2 = d2[keptAt[k]];
                  if (dj2 < support2 && j != i && m < count) {
                    out[m++] = j;
                    sum += mass[j] * splineF(std::sqrt(dj2) * ih);
                  }
                }
                lists->len[i] = m;
                lists->kernelSum[i] = sum;
              }
              continue;
            }
          }
          again.push_back(i);
        }
        pending.swap(again);
        reach *= 1.6;
        grown = true;
      }
    }
  }
  if (degenerate.load() >= 0)
    throw std::invalid_argument("cannot choose h for " + std::to_string(count) + " neighbours: more than " +
                                std::to_string(count + 1) + " particles coincide at particle " +
                                std::to_string(degenerate.load()));
  return hSorted;
}

}  // namespace

std::vector<double> fixedNeighbourH(const BucketTree& tree, std::size_t count) {
  return toOriginalOrder(tree, knn(tree, count, nullptr));
}

WholeField wholeFieldFixedCount(const BucketTree& tree, const Polytrope& eos, std::size_t count) {
  NeighbourLists lists;
  const std::vector<double> hs = knn(tree, count, &lists);
  const std::size_t n = tree.size();
  const double* x = tree.x().data();
  const double* y = tree.y().data();
  const double* z = tree.z().data();
  const double* m = tree.m().data();
  std::vector<double> rho(n), a(n), gx(n), gy(n), gz(n);
  // eq. (4) from the kernel sums the search took, then eq. (3) in the gather form with each particle's own h,
  // over its neighbour list.
#pragma omp parallel
  {
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      const double ih = 1.0 / hs[i];
      rho[i] = lists.kernelSum[i] * std::numbers::inv_pi * ih * ih * ih;
      a[i] = eos.pressureOverRhoSquared(rho[i]);
    }
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      const double ih = 1.0 / hs[i];
      const std::uint32_t* nb = &lists.ids[i * lists.stride];
      double sx = 0.0, sy = 0.0, sz = 0.0;
      for (std::uint32_t q = 0; q < lists.len[i]; ++q) {
        const std::uint32_t j = nb[q];
        const double dx = x[i] - x[j], dy = y[i] - y[j], dz = z[i] - z[j];
        const double w = m[j] * (a[i] + a[j]) * splineGOverV(std::sqrt(dx * dx + dy * dy + dz * dz) * ih);
        sx += w * dx;
        sy += w * dy;
        sz += w * dz;
      }
      const double scale = std::numbers::inv_pi * ih * ih * ih * ih * ih;  // ∂W/∂r / r = g(v)/(π h⁵)
      gx[i] = sx * scale;
      gy[i] = sy * scale;
      gz[i] = sz * scale;
    }
  }
  return inOriginalOrder(tree, toOriginalOrder(tree, hs), rho, lists.len, gx, gy, gz);
}

}  // namespace sphx
