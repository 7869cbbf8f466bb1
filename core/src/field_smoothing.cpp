// h per particle for the whole-field engine: for a neighbour count (usual SPH) and for the η rule
// (h = η (m/ρ)^{1/3}, the rule of GADGET, SWIFT and Phantom). Both work i-cluster by i-cluster over
// the j-clusters within a reach of the cluster's box, grown until it provably holds what is needed.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "field_engine_internal.hpp"
#include "sphx/field_engine.hpp"

namespace sphx {

using cluster::kI;
using cluster::kJ;

namespace {

// i-clusters per walk of the neighbour search (each takes its own candidates from the walk's).
constexpr std::size_t kKnnChunk = 8;

std::size_t lanesOf(const std::vector<std::uint32_t>& ranges) {
  std::size_t lanes = 0;
  for (std::size_t r = 0; r < ranges.size(); r += 2) lanes += (ranges[r + 1] - ranges[r]) * kJ;
  return lanes;
}

double diagonal(const BucketTree::Box& b) {
  double d2 = 0.0;
  for (int k = 0; k < 3; ++k) d2 += (b.hi[k] - b.lo[k]) * (b.hi[k] - b.lo[k]);
  return std::sqrt(d2);
}

// The diagonal of the sample's box.
double sampleSize(const BucketTree& tree) {
  BucketTree::Box all = tree.iBox(0);
  for (std::size_t c = 1; c < tree.iClusters(); ++c)
    for (int k = 0; k < 3; ++k) {
      all.lo[k] = std::min(all.lo[k], tree.iBox(c).lo[k]);
      all.hi[k] = std::max(all.hi[k], tree.iBox(c).hi[k]);
    }
  return std::max(diagonal(all), 1e-300);
}

// h for `count` neighbours of every particle, in curve order. For each i-cluster: every particle
// within reach R of its box is a candidate; each particle keeps the candidates' d² below a cut (a
// little above the previous particle's (count+1)-th d²; widened until count + 2 values, itself
// included, lie below it) and selects its (count+1)-th. That is the true (count+1)-th nearest when it
// lies inside R: nothing outside the candidates is nearer than R. Otherwise R grows.
std::vector<double> knnH(const BucketTree& tree, std::size_t count, const WorkControl& control, double support) {
  const std::size_t n = tree.size();
  if (count == 0 || n < 2 || count >= n - 1)
    throw std::invalid_argument("the neighbour count (" + std::to_string(count) + ") must be between 1 and N - 2");
  const cluster::Kernels& k = cluster::kernels();
  const cluster::Arrays arrays{tree.x().data(), tree.y().data(), tree.z().data(), tree.m().data(),
                               nullptr,         nullptr,         nullptr};
  const std::size_t nc = tree.iClusters(), want = count + 2, allLanes = tree.padded();
  const double size = sampleSize(tree);
  const double minReach = 1e-6 * size;  // coincident particles need no more
  const double firstReach = size * std::cbrt(static_cast<double>(want) / static_cast<double>(n));
  std::vector<double> hSorted(n);
  std::atomic<long long> degenerate{-1};
  const auto chunks = static_cast<std::ptrdiff_t>((nc + kKnnChunk - 1) / kKnnChunk);
  const cluster::BoxArrays boxes{{tree.jBoxArray(0).data(), tree.jBoxArray(1).data(), tree.jBoxArray(2).data()},
                                 {tree.jBoxArray(3).data(), tree.jBoxArray(4).data(), tree.jBoxArray(5).data()}};
  CancelPoll poll(control, "neighbour search", static_cast<std::size_t>(chunks));
#pragma omp parallel
  {
    std::vector<std::uint32_t> ranges, near;
    std::vector<double> kept;
    std::vector<std::size_t> pending, again;
    double guess2 = 0.0, lastMax2 = 0.0;
#pragma omp for schedule(dynamic, 16)  // runs of consecutive chunks: each reach is carried over from the one before
    for (std::ptrdiff_t q = 0; q < chunks; ++q) {
      poll.run([&] {
        const std::size_t c0 = static_cast<std::size_t>(q) * kKnnChunk;
        const std::size_t c1 = std::min(nc, c0 + kKnnChunk);
        BucketTree::Box chunkBox = tree.iBox(c0);
        for (std::size_t c = c0 + 1; c < c1; ++c) chunkBox = BucketTree::merged(chunkBox, tree.iBox(c));
        // One walk for the chunk, to the largest reach any of its clusters will use so far; each i-cluster
        // takes from it the j-clusters within its own reach: a little more than the largest (count+1)-th
        // distance of the cluster before it along the curve, or for a thread's first a guess that the
        // growth below corrects.
        double walked = -1.0;
        std::size_t lanes = 0;
        for (std::size_t c = c0; c < c1; ++c) {
          const bool guessed = !(lastMax2 > 0.0);
          double reach = std::max(minReach, guessed ? firstReach : 1.15 * std::sqrt(lastMax2));
          double clusterMax2 = 0.0;
          pending.clear();
          for (std::size_t s = c * kI; s < std::min(n, (c + 1) * kI); ++s) pending.push_back(s);
          bool grown = false;
          while (!pending.empty()) {
            if (reach > walked) {
              walked = std::max(reach, walked * 1.3);
              ranges.clear();
              tree.jRangesNear(chunkBox, walked, ranges);
              lanes = lanesOf(ranges);
              near.resize(lanes / kJ + kJ);
            }
            const std::size_t m = k.boxFilter(boxes, tree.iBox(c).lo, tree.iBox(c).hi, reach * reach, ranges.data(),
                                              ranges.size() / 2, near.data());
            const std::size_t mineLanes = m * kJ;
            // A first guess far too large brings in far more candidates than needed (each costs every
            // particle a distance): shrink it before any is visited.
            const std::size_t plenty = 16 * want + 8 * kJ;
            if (guessed && !grown && mineLanes > plenty && reach > minReach) {
              const double excess = 0.5 * static_cast<double>(plenty) / static_cast<double>(mineLanes);
              reach = std::max(minReach, reach * std::clamp(std::cbrt(excess), 0.3, 0.9));
              continue;
            }
            const bool everything = mineLanes == allLanes;
            const double reach2 = everything ? std::numeric_limits<double>::infinity() : reach * reach;
            kept.resize(mineLanes + kJ);
            again.clear();
            for (const std::size_t i : pending) {
              const double xi = tree.x()[i], yi = tree.y()[i], zi = tree.z()[i];
              double cut = guess2 > 0.0 ? std::min(1.1 * guess2, reach2) : reach2;
              std::size_t got = k.keepBelow(arrays, xi, yi, zi, near.data(), m, cut, kept.data());
              for (int widen = 0; got < want && cut < reach2; ++widen) {
                const double short3 = static_cast<double>(want) / static_cast<double>(std::max<std::size_t>(got, 1));
                cut = widen < 4 ? std::min(reach2, cut * std::max(1.21, 1.1 * std::cbrt(short3 * short3))) : reach2;
                got = k.keepBelow(arrays, xi, yi, zi, near.data(), m, cut, kept.data());
              }
              if (got < want && everything) {
                // Every particle is a candidate and fewer than count + 2 lie at a finite d²: the others are so
                // far that d² overflows, so the (count+1)-th distance, and h, are infinite (as the oracle says).
                hSorted[i] = std::numeric_limits<double>::infinity();
                continue;
              }
              if (got >= want) {
                const auto mid = kept.begin() + static_cast<std::ptrdiff_t>(count + 1);
                std::nth_element(kept.begin(), mid, kept.begin() + static_cast<std::ptrdiff_t>(got));
                const double outer2 = *mid;
                if (outer2 < reach2 || everything) {  // everything: no nearer particle exists anywhere
                  // Below position count+1 all values are smaller: the count-th other is their largest.
                  const double inner2 = *std::max_element(kept.begin(), mid);
                  const double h = hForNeighbourCount(std::sqrt(inner2), std::sqrt(outer2), support);
                  hSorted[i] = h;
                  guess2 = outer2;
                  clusterMax2 = std::max(clusterMax2, outer2);
                  if (!(h > 0.0)) degenerate.store(static_cast<long long>(tree.order()[i]));
                  continue;
                }
              }
              again.push_back(i);
            }
            pending.swap(again);
            if (!pending.empty()) reach *= 1.3;
            grown = true;
          }
          lastMax2 = clusterMax2;
        }
      });
    }
  }
  poll.finish();
  if (degenerate.load() >= 0)
    throw std::invalid_argument("cannot choose h for " + std::to_string(count) + " neighbours: more than " +
                                std::to_string(count + 1) + " particles coincide at particle " +
                                std::to_string(degenerate.load()));
  return hSorted;
}

// h of the η rule for every particle, in curve order: Newton's method inside a bracket (EtaNewton)
// from the h that holds the neighbour count of a uniform distribution. The kI particles of an
// i-cluster step in lockstep over one list of the j-clusters within 1.1 times their largest starting
// 2h (pruned to those within it of some particle); a particle whose 2h outgrows that list finishes on
// its own, over every particle within a reach grown until the root lies inside it.
std::vector<double> etaH(const BucketTree& tree, double eta, const WorkControl& control, KernelKind kernel) {
  const std::size_t n = tree.size(), np = tree.padded(), nc = tree.iClusters(), allLanes = tree.padded();
  checkEtaRule(eta, n, kernel);
  const KernelConstants kc = kernelConstants(kernel);
  const double z = kc.support;  // 2 for eq. (2): the support is zh
  for (std::size_t s = 0; s < n; ++s)
    if (!(kc.invNorm * tree.m()[s] * eta * eta * eta < kc.f0 * tree.totalMass()))  // S(h → ∞) = f(0) M
      throw std::invalid_argument(etaTooMassiveMessage(static_cast<long long>(tree.order()[s]), kernel));
  const std::vector<double> start = knnH(tree, etaNeighbourCount(eta, n, kernel), control, z);
  const cluster::Kernels& k = cluster::kernels(static_cast<int>(kernel));
  std::vector<double> ih(np, 0.0), s2(np, 0.0), reachOf(nc, 0.0);
  for (std::size_t c = 0; c < nc; ++c) {
    for (std::size_t s = c * kI; s < std::min(n, (c + 1) * kI); ++s) reachOf[c] = std::max(reachOf[c], 1.1 * z * start[s]);
    for (std::size_t s = c * kI; s < std::min(n, (c + 1) * kI); ++s) s2[s] = reachOf[c] * reachOf[c];  // for the prune
  }
  const cluster::Arrays arrays{tree.x().data(), tree.y().data(), tree.z().data(), tree.m().data(),
                               nullptr,         ih.data(),       s2.data()};
  const engine::PairLists lists = engine::buildPairLists(tree, arrays, [&](std::size_t c) { return reachOf[c]; }, false, control);
  std::vector<double> hSorted(n);
  std::atomic<long long> coincident{-1};
  const auto nClusters = static_cast<std::ptrdiff_t>(nc);
  CancelPoll poll(control, "eta rule", nc);
#pragma omp parallel
  {
    std::vector<std::uint32_t> ranges, wide;
#pragma omp for schedule(dynamic, 16)
    for (std::ptrdiff_t q = 0; q < nClusters; ++q) {
      poll.run([&] {
        const auto c = static_cast<std::size_t>(q);
        const std::size_t lo = c * kI, hi = std::min(n, lo + kI);
        EtaNewton lane[kI];
        bool active[kI] = {};
        for (std::size_t s = lo; s < hi; ++s) {
          lane[s - lo] = EtaNewton{kc.invNorm * tree.m()[s] * eta * eta * eta, start[s]};
          active[s - lo] = true;
        }
        for (;;) {
          bool any = false;
          for (std::size_t s = lo; s < hi; ++s) {
            EtaNewton& e = lane[s - lo];
            // Within the list while 2h stays inside its reach (the list holds every particle that near).
            active[s - lo] = !e.done && z * e.h < reachOf[c];
            any = any || active[s - lo];
            ih[s] = active[s - lo] ? 1.0 / e.h : 0.0;
            s2[s] = active[s - lo] ? (z * e.h) * (z * e.h) : 0.0;
          }
          if (!any) break;
          double S[kI], D[kI];
          k.etaSums(arrays, c, lists.of(c), lists.count[c], S, D);
          for (std::size_t s = lo; s < hi; ++s)
            if (active[s - lo]) lane[s - lo].step(S[s - lo], D[s - lo]);
        }
        // Those whose 2h outgrew the list finish one at a time, over every j-cluster within a reach grown
        // until the root lies inside it.
        for (std::size_t s = lo; s < hi; ++s) {
          EtaNewton& e = lane[s - lo];
          for (double reach = 1.5 * reachOf[c]; !e.done; reach *= 1.6) {
            ranges.clear();
            tree.jRangesNear(tree.iBox(c), reach, ranges);
            wide.clear();
            for (std::size_t t = 0; t < ranges.size(); t += 2)
              for (std::uint32_t j = ranges[t]; j < ranges[t + 1]; ++j) wide.push_back(j);
            const bool everything = wide.size() * kJ == allLanes;
            const double limit = everything ? std::numeric_limits<double>::infinity() : reach;
            while (!e.done && z * e.h < limit) {
              double S = 0.0, D = 0.0;
              k.kernelSums(arrays, tree.x()[s], tree.y()[s], tree.z()[s], 1.0 / e.h, (z * e.h) * (z * e.h),
                           wide.data(), wide.size(), S, D);
              e.step(S, D);
            }
          }
          hSorted[s] = e.h;
          if (e.failed) coincident.store(static_cast<long long>(tree.order()[s]));
        }
      });
    }
  }
  poll.finish();
  if (coincident.load() >= 0) throw std::invalid_argument(noEtaRootMessage(coincident.load()));
  return hSorted;
}

}  // namespace

std::vector<double> fixedNeighbourH(const BucketTree& tree, std::size_t count, const WorkControl& control,
                                    KernelKind kernel) {
  return engine::toOriginalOrder(tree, knnH(tree, count, control, kernelConstants(kernel).support));
}

std::vector<double> etaRuleH(const BucketTree& tree, double eta, const WorkControl& control, KernelKind kernel) {
  return engine::toOriginalOrder(tree, etaH(tree, eta, control, kernel));
}

WholeField wholeFieldFixedCount(const BucketTree& tree, const Polytrope& eos, std::size_t count,
                                 const WorkControl& control, KernelKind kernel) {
  return engine::fieldInCurveOrder(tree, eos, knnH(tree, count, control, kernelConstants(kernel).support), control,
                                   kernel);
}

WholeField wholeFieldEta(const BucketTree& tree, const Polytrope& eos, double eta, const WorkControl& control,
                         KernelKind kernel) {
  return engine::fieldInCurveOrder(tree, eos, etaH(tree, eta, control, kernel), control, kernel);
}

}  // namespace sphx
