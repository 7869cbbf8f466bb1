// h per particle for the whole-field engine: for a neighbour count (usual SPH) and for the η rule
// (h = η (m/ρ)^{1/3}, the rule of GADGET, SWIFT and Phantom). Both work i-cluster by i-cluster over
// the j-clusters within a reach of the cluster's box, grown until it provably holds what is needed.
#include <algorithm>
#include <atomic>
#include <cstdlib>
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





// Particles per task of the neighbour search (a whole number of chunks of the pair lists).
constexpr std::size_t kKnnBlock = 64;
static_assert(kKnnBlock % (engine::PairLists::kChunk * kI) == 0);
// Up to this many neighbours the search also gives the pair lists; beyond, the lists are dense and the
// walk of buildPairLists costs less than merging each particle's leaves.
constexpr std::size_t kListsUpTo = 128;

// SPHX_SEARCH_LISTS (for tests and timing): "walk" has every i-cluster take its list from a walk of its
// own (the search's fallback), "off" leaves the lists to buildPairLists; unset or "search", the search's.
enum class ListSource { Search, Walk, Off };
ListSource listSource() {
  static const ListSource source = [] {
    const char* env = std::getenv("SPHX_SEARCH_LISTS");
    const std::string v = env != nullptr ? env : "search";
    if (v == "search") return ListSource::Search;
    if (v == "walk") return ListSource::Walk;
    if (v == "off") return ListSource::Off;
    throw std::runtime_error("SPHX_SEARCH_LISTS must be search, walk or off, got '" + v + "'");
  }();
  return source;
}

struct KnnResult {
  std::vector<double> h;  // curve order
  engine::PairLists lists;
  bool hasLists = false;
};

// h for `count` neighbours of every particle, in curve order: from the count-th and (count+1)-th
// nearest other particle (the (count+1)-th and (count+2)-th d² with itself), found exactly by the
// kernels' search of the k-d tree (Kernels::nearest). With `lists` (and count ≤ kListsUpTo) also the
// gather form's pair lists for those h: per i-cluster, in increasing order, the leaves in which one of
// its particles found a d² below its (ζh)², which are the j-clusters holding a pair inside a support
// (what buildPairLists's prune keeps), since every d² below the search's final cut was seen and (ζh)² is
// below it; where it is not (or a particle scanned too many leaves to keep), the cluster's list comes
// from a walk of its own.
KnnResult knnH(const BucketTree& tree, std::size_t count, const WorkControl& control, double support,
               bool lists = false) {
  const std::size_t n = tree.size();
  if (count == 0 || n < 2 || count >= n - 1)
    throw std::invalid_argument("the neighbour count (" + std::to_string(count) + ") must be between 1 and N - 2");
  const cluster::Kernels& k = cluster::kernels();
  const std::size_t np = tree.padded(), nc = tree.iClusters(), nj = np / kJ;
  KnnResult result;
  result.hasLists = lists && count <= kListsUpTo && listSource() != ListSource::Off;
  const bool ownWalks = listSource() == ListSource::Walk;
  std::vector<double> s2(result.hasLists ? np : 0, 0.0);
  const cluster::Arrays arrays{tree.x().data(), tree.y().data(), tree.z().data(), tree.m().data(),
                               nullptr,         nullptr,         result.hasLists ? s2.data() : nullptr};
  const cluster::KnnTree walk = engine::walkOf(tree);
  const cluster::BoxArrays boxes = engine::boxesOf(tree);
  const std::size_t want = count + 2, slot = result.hasLists ? 32 + want : 0;
  std::vector<double>& hSorted = result.h;
  hSorted.assign(n, 0.0);
  engine::PairLists& pl = result.lists;
  if (result.hasLists) {
    pl.js.resize((nc + engine::PairLists::kChunk - 1) / engine::PairLists::kChunk);
    pl.begin.resize(nc);
    pl.count.resize(nc);
  }
  std::atomic<long long> degenerate{-1};
  const auto blocks = static_cast<std::ptrdiff_t>((n + kKnnBlock - 1) / kKnnBlock);
  CancelPoll poll(control, "neighbour search", static_cast<std::size_t>(blocks));
#pragma omp parallel
  {
    std::vector<double> scratch(3 * (2 * want + 3 * kJ)), inner2(kKnnBlock), outer2(kKnnBlock), cut(kKnnBlock),
        least(kKnnBlock * slot);
    std::vector<std::uint32_t> leaf(kKnnBlock * slot), leaves(kKnnBlock), stamp(result.hasLists ? nj : 0, ~0U), mine,
        rangeBuffer, near;
    const cluster::KnnOut out{inner2.data(), outer2.data(), cut.data(), slot, leaf.data(), least.data(), leaves.data()};
#pragma omp for schedule(dynamic, 2)
    for (std::ptrdiff_t q = 0; q < blocks; ++q) {
      poll.run([&] {
        const std::size_t lo = static_cast<std::size_t>(q) * kKnnBlock, hi = std::min(n, lo + kKnnBlock);
        k.nearest(arrays, walk, lo, hi, want, scratch.data(), out);
        for (std::size_t i = lo; i < hi; ++i) {
          const double outer = outer2[i - lo];
          if (!(outer < std::numeric_limits<double>::infinity())) {
            // Fewer than count + 2 particles lie at a finite d²: the others are so far that d² overflows,
            // so the (count+1)-th distance, and h, are infinite (as the oracle says).
            hSorted[i] = std::numeric_limits<double>::infinity();
          } else {
            hSorted[i] = hForNeighbourCount(std::sqrt(inner2[i - lo]), std::sqrt(outer), support);
            if (!(hSorted[i] > 0.0)) degenerate.store(static_cast<long long>(tree.order()[i]));
          }
          if (result.hasLists) s2[i] = (support * hSorted[i]) * (support * hSorted[i]);  // as fieldInCurveOrder
        }
        if (!result.hasLists) return;
        for (std::size_t c = lo / kI; c < (hi + kI - 1) / kI; ++c) {
          auto& dst = pl.js[c / engine::PairLists::kChunk];
          pl.begin[c] = static_cast<std::uint32_t>(dst.size());
          bool complete = !ownWalks;
          for (std::size_t i = c * kI; i < std::min(n, (c + 1) * kI); ++i)
            complete = complete && leaves[i - lo] <= slot && s2[i] <= cut[i - lo];
          if (complete) {
            mine.clear();
            for (std::size_t i = c * kI; i < std::min(n, (c + 1) * kI); ++i)
              for (std::size_t e = (i - lo) * slot; e < (i - lo) * slot + leaves[i - lo]; ++e)
                if (least[e] < s2[i] && stamp[leaf[e]] != c) {
                  stamp[leaf[e]] = static_cast<std::uint32_t>(c);
                  mine.push_back(leaf[e]);
                }
            std::sort(mine.begin(), mine.end());
            dst.insert(dst.end(), mine.begin(), mine.end());
          } else {  // a walk of its own, to the support of its largest h
            double reach = 0.0;
            for (std::size_t i = c * kI; i < std::min(n, (c + 1) * kI); ++i) reach = std::max(reach, support * hSorted[i]);
            const std::span<const std::uint32_t> ranges =
                engine::rangesNear(k, walk, tree, tree.iBox(c), reach * reach, 0, rangeBuffer);
            std::size_t lanes = 0;
            for (std::size_t r = 0; r < ranges.size(); r += 2) lanes += ranges[r + 1] - ranges[r];
            near.resize(lanes + kJ);
            const std::size_t m = k.boxFilter(boxes, tree.iBox(c).lo, tree.iBox(c).hi, reach * reach, ranges.data(),
                                              ranges.size() / 2, near.data());
            dst.resize(pl.begin[c] + m);
            dst.resize(pl.begin[c] + k.prune(arrays, c, near.data(), m, dst.data() + pl.begin[c]));
          }
          pl.count[c] = static_cast<std::uint32_t>(dst.size() - pl.begin[c]);
        }
      });
    }
  }
  poll.finish();
  if (degenerate.load() >= 0)
    throw std::invalid_argument("cannot choose h for " + std::to_string(count) + " neighbours: more than " +
                                std::to_string(count + 1) + " particles coincide at particle " +
                                std::to_string(degenerate.load()));
  return result;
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
  const std::vector<double> start = knnH(tree, etaNeighbourCount(eta, n, kernel), control, z).h;
  const cluster::Kernels& k = cluster::kernels(static_cast<int>(kernel));
  std::vector<double> ih(np, 0.0), s2(np, 0.0), reachOf(nc, 0.0);
  for (std::size_t c = 0; c < nc; ++c) {
    for (std::size_t s = c * kI; s < std::min(n, (c + 1) * kI); ++s) reachOf[c] = std::max(reachOf[c], 1.1 * z * start[s]);
    for (std::size_t s = c * kI; s < std::min(n, (c + 1) * kI); ++s) s2[s] = reachOf[c] * reachOf[c];  // for the prune
  }
  const cluster::Arrays arrays{tree.x().data(), tree.y().data(), tree.z().data(), tree.m().data(),
                               nullptr,         ih.data(),       s2.data()};
  const engine::PairLists lists = engine::buildPairLists(tree, arrays, [&](std::size_t c) { return reachOf[c]; }, false, control);
  const cluster::KnnTree walk = engine::walkOf(tree);
  std::vector<double> hSorted(n);
  std::atomic<long long> coincident{-1};
  const auto nClusters = static_cast<std::ptrdiff_t>(nc);
  CancelPoll poll(control, "eta rule", nc);
#pragma omp parallel
  {
    std::vector<std::uint32_t> rangeBuffer, wide;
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
            const std::span<const std::uint32_t> ranges =
                engine::rangesNear(k, walk, tree, tree.iBox(c), reach * reach, 0, rangeBuffer);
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
  return engine::toOriginalOrder(tree, knnH(tree, count, control, kernelConstants(kernel).support).h);
}

std::vector<double> etaRuleH(const BucketTree& tree, double eta, const WorkControl& control, KernelKind kernel) {
  return engine::toOriginalOrder(tree, etaH(tree, eta, control, kernel));
}

WholeField wholeFieldFixedCount(const BucketTree& tree, const Polytrope& eos, std::size_t count,
                                 const WorkControl& control, KernelKind kernel) {
  KnnResult r = knnH(tree, count, control, kernelConstants(kernel).support, true);
  return engine::fieldInCurveOrder(tree, eos, r.h, control, kernel, r.hasLists ? &r.lists : nullptr);
}

WholeField wholeFieldEta(const BucketTree& tree, const Polytrope& eos, double eta, const WorkControl& control,
                         KernelKind kernel) {
  return engine::fieldInCurveOrder(tree, eos, etaH(tree, eta, control, kernel), control, kernel);
}

}  // namespace sphx
