#pragma once
// The whole-field engine: every particle's SPH density, eq. (4), and pressure field, eq. (3), at once,
// for any h per particle. Its design follows the clustered pair lists of molecular dynamics (GROMACS's
// NxM scheme): particles ordered by a k-d split (halved by count along the widest axis) are cut into
// i-clusters of 4 and j-clusters of 8, the k-d tree's leaves; each i-cluster keeps a list of the
// j-clusters within reach of its bounding box, found once through that tree (or, for usual SPH, from
// the neighbour search itself); one SIMD kernel computes a whole cluster pair
// from registers, with masks for the pairs out of range, and the same lists serve every pass. Each
// particle sums its own terms (the gather form) in list order, so the results do not depend on the
// thread count. Kernels for AVX-512, AVX2 and baseline x86-64 are chosen at run time.
#include <cstdint>
#include <vector>

#include "sphx/cancel.hpp"
#include "sphx/eos.hpp"
#include "sphx/kernel.hpp"
#include "sphx/smoothing.hpp"
#include "sphx/types.hpp"

namespace sphx {

class BucketTree {
 public:
  // Throws std::invalid_argument for no particles, non-finite positions or a coordinate of magnitude
  // 1e299 or more (the padding lanes sit at 10³⁰⁰).
  BucketTree(const Eigen::Ref<const Positions>& x, const Eigen::VectorXd& m);

  std::size_t size() const noexcept { return m_order.size(); }
  // Padded to whole j-clusters (8): lanes past size() sit at 10³⁰⁰ with zero mass.
  std::size_t padded() const noexcept { return m_x.size(); }
  // Curve order: sorted index s holds original particle m_order[s].
  const std::vector<ParticleId>& order() const noexcept { return m_order; }
  const std::vector<double>& x() const noexcept { return m_x; }
  const std::vector<double>& y() const noexcept { return m_y; }
  const std::vector<double>& z() const noexcept { return m_z; }
  const std::vector<double>& m() const noexcept { return m_m; }
  double totalMass() const noexcept { return m_totalMass; }

  struct Box {
    double lo[3], hi[3];
  };
  std::size_t iClusters() const noexcept { return m_iBox.size(); }
  const Box& iBox(std::size_t c) const { return m_iBox[c]; }
  static Box merged(const Box& a, const Box& b);
  // The j-clusters' boxes as arrays, padded by 8 entries: lo x, y, z then hi x, y, z.
  const std::vector<double>& jBoxArray(int k) const { return m_jBoxSoA[static_cast<std::size_t>(k)]; }

 struct Point;  // the build's scratch: a position and its id

  // The tree's nodes as arrays (for the neighbour search's walk): box lo x, y, z, hi x, y, z; children
  // (−1 for a leaf); parent (−1 for the root); a node's first j-cluster; and each j-cluster's leaf.
  struct NodeArrays {
    std::vector<double> box[6];
    std::vector<std::int32_t> left, right, parent, leafOf;
    std::vector<std::uint32_t> first;
    // The same tree 8 wide: per node its 8 children's boxes (lo x, y, z, hi x, y, z, 8 each) and the
    // children (≥ 0 a node, < 0 leaf j as −1 − j; empty slots have lo = +∞, hi = −∞).
    std::vector<double> wideBox;
    std::vector<std::int32_t> wideChild;
    // Per node its 8 children's j-cluster ranges [wideLo, wideHi) (empty slots 0, 0).
    std::vector<std::uint32_t> wideLo, wideHi;
    // Per wide node its parent (−1 for the root) and own box (lo x, y, z, hi x, y, z); per j-cluster the
    // wide node holding it.
    std::vector<std::int32_t> wideParent;
    std::vector<double> wideOwnBox;
    std::vector<std::int32_t> wideLeafParent;
  };
  const NodeArrays& nodeArrays() const noexcept { return m_nodeArrays; }

 private:
  struct Node {
    Box box;
    std::uint32_t lo, hi;  // j-cluster range
    std::int32_t left, right;  // −1 for a leaf (one j-cluster)
  };
  void split(Point* pts, std::size_t n, std::uint32_t lo, std::uint32_t hi, std::size_t id);
  std::int32_t widen(std::int32_t b, std::int32_t parent);
  std::vector<ParticleId> m_order;
  std::vector<double> m_x, m_y, m_z, m_m;
  std::vector<Box> m_iBox;
  std::vector<double> m_jBoxSoA[6];
  std::vector<Node> m_nodes;
  NodeArrays m_nodeArrays;
  double m_totalMass = 0.0;
};

struct WholeField {
  std::vector<double> h;                  // per particle, original order
  std::vector<double> rho;                // eq. (4)
  Positions field;                        // eq. (3), one column per particle
  std::vector<std::uint32_t> neighbours;  // others within 2h
};

// Per-particle h for `count` neighbours (2h midway between the count-th and (count+1)-th nearest other
// particle), in original order. Throws std::invalid_argument if count ≥ N − 1 or h would be 0.
std::vector<double> fixedNeighbourH(const BucketTree& tree, std::size_t count, const WorkControl& control = {},
                                    KernelKind kernel = KernelKind::M4);

// Per-particle h of the η rule, h_i = η (m_i/ρ_i)^{1/3} with ρ_i from eq. (4) at h_i itself: the root of
// Σ_j m_j f(r_ij/h)/π = m_i η³, whose left side never decreases in h (so the root is unique). Solved
// per particle by Newton's method inside a bracket, to a few ulps. In original order. Throws
// std::invalid_argument where no root exists (η ≤ π^(−1/3), or a mass so large that π m_i η³ ≥ M).
std::vector<double> etaRuleH(const BucketTree& tree, double eta, const WorkControl& control = {},
                             KernelKind kernel = KernelKind::M4);

// eq. (4) then eq. (3), gather form, with h per particle in original order.
// `control` (here and above) is polled by every pass ("neighbour search", "eta rule", "pair lists",
// "density", "force"): a cancel throws Cancelled; the sink hears each pass's progress.
// `kernel` (here and below) is the smoothing kernel: its support ζh replaces 2h, its σ and shape eq. (2)'s.
WholeField wholeField(const BucketTree& tree, const Polytrope& eos, std::vector<double> h,
                      const WorkControl& control = {}, KernelKind kernel = KernelKind::M4);

// Usual SPH: h from fixedNeighbourH, then wholeField with those h.
WholeField wholeFieldFixedCount(const BucketTree& tree, const Polytrope& eos, std::size_t count,
                                 const WorkControl& control = {}, KernelKind kernel = KernelKind::M4);

// The η rule: h from etaRuleH, then wholeField with those h.
WholeField wholeFieldEta(const BucketTree& tree, const Polytrope& eos, double eta, const WorkControl& control = {},
                         KernelKind kernel = KernelKind::M4);

// The instruction set of the whole-field kernels in use ("avx512", "avx2" or "sse2").
const char* wholeFieldIsa();

}  // namespace sphx
