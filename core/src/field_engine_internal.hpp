#pragma once
// Private to the whole-field engine's two files (field_engine.cpp: the tree, the pair lists and the
// passes; field_smoothing.cpp: h for a neighbour count and for the η rule): the pair lists and the way
// back from curve order.
#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include "cluster_kernels.hpp"
#include "sphx/cancel.hpp"
#include "sphx/field_engine.hpp"

namespace sphx::engine {

// Per i-cluster, the j-clusters its particles interact with. Work goes in chunks of kChunk consecutive
// i-clusters (neighbours along the curve, so they share most of their j-clusters in cache); each
// chunk's lists are one array.
struct PairLists {
  static constexpr std::size_t kChunk = 8;
  std::vector<std::vector<std::uint32_t>> js;  // per chunk: j-cluster indices
  std::vector<std::uint32_t> begin, count;      // per i-cluster: its first entry in its chunk's array, entries

  std::size_t chunks() const { return js.size(); }
  const std::uint32_t* of(std::size_t c) const { return js[c / kChunk].data() + begin[c]; }
};

// The tree's arrays as the kernels walk them.
inline cluster::KnnTree walkOf(const BucketTree& tree) {
  const BucketTree::NodeArrays& na = tree.nodeArrays();
  return {{na.box[0].data(), na.box[1].data(), na.box[2].data()},
          {na.box[3].data(), na.box[4].data(), na.box[5].data()},
          na.left.data(),
          na.right.data(),
          na.parent.data(),
          na.first.data(),
          na.leafOf.data(),
          na.wideBox.data(),
          na.wideChild.data(),
          na.wideLo.data(),
          na.wideHi.data(),
          na.wideParent.data(),
          na.wideOwnBox.data(),
          na.wideLeafParent.data()};
}

// The j-clusters' boxes as the kernels read them.
inline cluster::BoxArrays boxesOf(const BucketTree& tree) {
  return {{tree.jBoxArray(0).data(), tree.jBoxArray(1).data(), tree.jBoxArray(2).data()},
          {tree.jBoxArray(3).data(), tree.jBoxArray(4).data(), tree.jBoxArray(5).data()}};
}

// Kernels::rangesNear: its ranges (pairs of entries) in `buffer`, which is sized once to the most any walk
// can give (two entries per j-cluster). The kernels' units may not run standard-library code compiled
// with their ISA's flags, so they write to the raw array.
inline std::span<const std::uint32_t> rangesNear(const cluster::Kernels& k, const cluster::KnnTree& walk,
                                                 const BucketTree& tree, const BucketTree::Box& box, double r2,
                                                 std::uint32_t from, std::vector<std::uint32_t>& buffer) {
  const std::size_t most = 2 * (tree.padded() / cluster::kJ) + 2;
  if (buffer.size() < most) buffer.resize(most);
  return {buffer.data(), k.rangesNear(walk, box.lo, box.hi, r2, from, buffer.data())};
}

// The lists for particles with support² s2 (in arrays.s2), each i-cluster reaching radius(c) ≥ the
// largest 2h of its particles. One tree walk per chunk (around the union of its boxes, to the largest
// reach) gives the candidates; each i-cluster keeps those whose box lies within its reach and that hold
// at least one pair inside a support (the kernels' prune).
// half: only j-clusters at or after each i-cluster's own (the symmetric forms' lists).
template <class Radius>
PairLists buildPairLists(const BucketTree& tree, const cluster::Arrays& arrays, Radius&& radius, bool half = false,
                         const WorkControl& control = {}) {
  PairLists out;
  const cluster::Kernels& k = cluster::kernels();
  const std::size_t nc = tree.iClusters();
  const std::size_t chunks = (nc + PairLists::kChunk - 1) / PairLists::kChunk;
  const cluster::BoxArrays boxes = boxesOf(tree);
  const cluster::KnnTree walk = walkOf(tree);
  out.js.resize(chunks);
  out.begin.resize(nc);
  out.count.resize(nc);
  const auto nChunks = static_cast<std::ptrdiff_t>(chunks);
  CancelPoll poll(control, "pair lists", chunks);
#pragma omp parallel
  {
    std::vector<std::uint32_t> rangeBuffer, near, clipped;
#pragma omp for schedule(dynamic, 2)
    for (std::ptrdiff_t q = 0; q < nChunks; ++q) {
      poll.run([&] {
        auto& dst = out.js[static_cast<std::size_t>(q)];
        const std::size_t c0 = static_cast<std::size_t>(q) * PairLists::kChunk, c1 = std::min(nc, c0 + PairLists::kChunk);
        BucketTree::Box box = tree.iBox(c0);
        double reach = 0.0;
        for (std::size_t c = c0; c < c1; ++c) {
          box = BucketTree::merged(box, tree.iBox(c));
          reach = std::max(reach, radius(c));
        }
        const std::span<const std::uint32_t> ranges =
            rangesNear(k, walk, tree, box, reach * reach,
                       half ? static_cast<std::uint32_t>(c0 * cluster::kI / cluster::kJ) : 0U, rangeBuffer);
        std::size_t lanes = 0;
        for (std::size_t r = 0; r < ranges.size(); r += 2) lanes += ranges[r + 1] - ranges[r];
        near.resize(lanes + cluster::kJ);
        for (std::size_t c = c0; c < c1; ++c) {
          const double r = radius(c);
          std::span<const std::uint32_t> use = ranges;
          if (half) {
            const auto own = static_cast<std::uint32_t>(c * cluster::kI / cluster::kJ);
            clipped.clear();
            for (std::size_t t = 0; t < ranges.size(); t += 2)
              if (ranges[t + 1] > own) {
                clipped.push_back(std::max(ranges[t], own));
                clipped.push_back(ranges[t + 1]);
              }
            use = clipped;
          }
          const std::size_t m = k.boxFilter(boxes, tree.iBox(c).lo, tree.iBox(c).hi, r * r, use.data(),
                                            use.size() / 2, near.data());
          out.begin[c] = static_cast<std::uint32_t>(dst.size());
          dst.resize(dst.size() + m);
          const std::size_t kept = k.prune(arrays, c, near.data(), m, dst.data() + out.begin[c]);
          dst.resize(out.begin[c] + kept);
          out.count[c] = static_cast<std::uint32_t>(kept);
        }
      });
    }
  }
  poll.finish();
  return out;
}

// Loops that only move data run on the threads from this many particles on: below, waking the other
// threads costs more than the loop (at N = 3000 each such region cost tens of µs on this machine).
inline constexpr std::size_t kThreadsFrom = std::size_t{1} << 15;

// Back from curve order to the original order. The writes scatter over the whole array (a cache miss
// each at large N), so the threads share them.
template <class T>
std::vector<T> toOriginalOrder(const BucketTree& tree, const std::vector<T>& sorted) {
  std::vector<T> out(tree.size());
  const auto n = static_cast<std::ptrdiff_t>(tree.size());
#pragma omp parallel for schedule(static) if (tree.size() >= kThreadsFrom)
  for (std::ptrdiff_t s = 0; s < n; ++s) {
    const auto k = static_cast<std::size_t>(s);
    out[tree.order()[k]] = sorted[k];
  }
  return out;
}

// The engine's field from h in curve order (padded); the result in original order.
// lists: the gather form's lists for these h, if the caller has them (used unless every h is the same,
// where the symmetric form needs its own).
WholeField fieldInCurveOrder(const BucketTree& tree, const Polytrope& eos, const std::vector<double>& hSorted,
                             const WorkControl& control = {}, KernelKind kernel = KernelKind::M4,
                             const PairLists* lists = nullptr);

}  // namespace sphx::engine
