#pragma once
// The whole-field engine: every particle's SPH density, eq. (4), and pressure field, eq. (3), at once.
// Particles are reordered along a Morton curve and cut into compact buckets under a binary tree; each
// bucket collects the buckets within reach once, and its particles stream those contiguous ranges
// through branch-free SIMD loops (AVX-512, AVX2 or baseline, chosen at run time).
#include <cstdint>
#include <vector>

#include "sphx/eos.hpp"
#include "sphx/smoothing.hpp"
#include "sphx/types.hpp"

namespace sphx {

class BucketTree {
 public:
  // Throws std::invalid_argument for no particles or non-finite positions.
  BucketTree(const Positions& x, const Eigen::VectorXd& m, std::size_t bucketSize = 8);

  std::size_t size() const noexcept { return m_order.size(); }
  // Curve order: sorted index s holds original particle m_order[s].
  const std::vector<ParticleId>& order() const noexcept { return m_order; }
  const std::vector<double>& x() const noexcept { return m_x; }
  const std::vector<double>& y() const noexcept { return m_y; }
  const std::vector<double>& z() const noexcept { return m_z; }
  const std::vector<double>& m() const noexcept { return m_m; }

  struct Node {
    std::uint32_t lo, hi;  // sorted-index range
    std::int32_t left, right;  // children, −1 for a bucket
    double min[3], max[3];
  };
  const std::vector<Node>& nodes() const noexcept { return m_nodes; }
  const std::vector<std::int32_t>& buckets() const noexcept { return m_buckets; }
  // The sorted-index ranges of every particle with index ≥ from within `radius` of the node's box, in
  // curve order, merged where adjacent.
  void rangesNear(std::int32_t node, double radius, std::vector<std::uint32_t>& ranges,
                  std::uint32_t from = 0) const;
  // The largest nodes whose box diagonal is at most maxDiagonal(node id) (or buckets, where even those
  // are larger), in curve order: they cover every particle once.
  template <class F>
  std::vector<std::int32_t> cover(F&& maxDiagonal) const {
    std::vector<std::int32_t> out;
    for (std::vector<std::int32_t> stack = {0}; !stack.empty();) {
      const std::int32_t id = stack.back();
      stack.pop_back();
      const Node& nd = m_nodes[static_cast<std::size_t>(id)];
      double diag2 = 0.0;
      for (int k = 0; k < 3; ++k) diag2 += (nd.max[k] - nd.min[k]) * (nd.max[k] - nd.min[k]);
      const double limit = maxDiagonal(id);
      if (nd.left < 0 || diag2 <= limit * limit) {
        out.push_back(id);
      } else {
        stack.push_back(nd.right);
        stack.push_back(nd.left);
      }
    }
    return out;
  }

 private:
  std::int32_t build(std::uint32_t lo, std::uint32_t hi, int bit, const std::vector<std::uint64_t>& keys,
                     std::size_t bucketSize);
  std::vector<ParticleId> m_order;
  std::vector<double> m_x, m_y, m_z, m_m;
  std::vector<Node> m_nodes;
  std::vector<std::int32_t> m_buckets;
};

struct WholeField {
  std::vector<double> h;                  // per particle, original order
  std::vector<double> rho;                // eq. (4)
  Positions field;                        // eq. (3), one column per particle
  std::vector<std::uint32_t> neighbours;  // others within 2h
};

// Per-particle h for `count` neighbours (2h midway between the count-th and (count+1)-th nearest other
// particle), in original order. Throws std::invalid_argument if count ≥ N − 1 or h would be 0.
std::vector<double> fixedNeighbourH(const BucketTree& tree, std::size_t count);

// eq. (4) then eq. (3), gather form, with h per particle in original order.
WholeField wholeField(const BucketTree& tree, const Polytrope& eos, std::vector<double> h);

// Usual SPH: h from fixedNeighbourH, then eq. (4) and eq. (3) in the gather form, each particle summing
// over the neighbour list its h search found (the same result as wholeField with those h).
WholeField wholeFieldFixedCount(const BucketTree& tree, const Polytrope& eos, std::size_t count);

}  // namespace sphx
