// The whole-field engine's tree (sphx/field_engine.hpp): the k-d order of the particles, their
// i- and j-clusters with boxes, the binary tree over the j-clusters and the same tree 8 wide, for the
// neighbour search (Kernels::nearest) and the pair lists' walk (Kernels::rangesNear).
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "field_engine_internal.hpp"
#include "sphx/field_engine.hpp"

namespace sphx {

using cluster::kI;
using cluster::kJ;

namespace {

using Box = BucketTree::Box;

// The box of points lo … hi − 1, point s's coordinates at at(s)[0 … 2].
template <class At>
Box boxOver(std::size_t lo, std::size_t hi, At at) {
  const double* p0 = at(lo);
  Box b{{p0[0], p0[1], p0[2]}, {p0[0], p0[1], p0[2]}};
  for (std::size_t s = lo + 1; s < hi; ++s) {
    const double* p = at(s);
    for (int k = 0; k < 3; ++k) {
      b.lo[k] = std::min(b.lo[k], p[k]);
      b.hi[k] = std::max(b.hi[k], p[k]);
    }
  }
  return b;
}


}  // namespace

BucketTree::Box BucketTree::merged(const Box& a, const Box& b) {
  Box out;
  for (int k = 0; k < 3; ++k) {
    out.lo[k] = std::min(a.lo[k], b.lo[k]);
    out.hi[k] = std::max(a.hi[k], b.hi[k]);
  }
  return out;
}


struct BucketTree::Point {
  double p[3];
  ParticleId id;
};

namespace {

using Point = BucketTree::Point;

int widestAxis(const Box& b) {
  int axis = 0;
  for (int k = 1; k < 3; ++k)
    if (b.hi[k] - b.lo[k] > b.hi[axis] - b.lo[axis]) axis = k;
  return axis;
}

// Points [0, count) split at `at` along the widest axis of box b: those before `at` lie at or below
// those after it.
void splitAt(Point* a, std::size_t count, std::size_t at, const Box& b) {
  const int axis = widestAxis(b);
  std::nth_element(a, a + at, a + count, [axis](const Point& u, const Point& v) { return u.p[axis] < v.p[axis]; });
}

// Ranges of more particles than this split in tasks of their own.
constexpr std::size_t kTaskGrain = std::size_t{1} << 15;

}  // namespace

// The k-d order: the points of j-clusters [lo, hi) (a node with `leaves` = hi − lo j-clusters, stored
// at `id` in preorder, its left subtree at id + 1 and its right at id + 2·⌊leaves/2⌋) are halved by count
// along the widest axis of their box, the left half a whole number of j-clusters, down to single
// j-clusters, which are halved into their two i-clusters the same way. Every box is then as compact as
// the points allow, in the dense core and the sparse halo alike. The shape of the tree depends on N
// alone, so its nodes can be filled by parallel tasks.
void BucketTree::split(Point* pts, std::size_t n, std::uint32_t lo, std::uint32_t hi, std::size_t id) {
  const std::size_t first = std::size_t{lo} * kJ, count = std::min(n, std::size_t{hi} * kJ) - first;
  Point* a = pts + first;
  const Box box = boxOver(0, count, [a](std::size_t s) { return a[s].p; });
  const auto leaves = hi - lo;
  m_nodes[id] = Node{box, lo, hi, -1, -1};
  if (leaves == 1) {
    if (count > kI) splitAt(a, count, kI, box);
    return;
  }
  const std::uint32_t half = leaves / 2;
  splitAt(a, count, std::size_t{half} * kJ, box);
  const std::size_t left = id + 1, right = id + 2 * std::size_t{half};
  m_nodes[id].left = static_cast<std::int32_t>(left);
  m_nodes[id].right = static_cast<std::int32_t>(right);
  if (count > kTaskGrain) {
#pragma omp task default(shared)
    split(pts, n, lo, lo + half, left);
    split(pts, n, lo + half, hi, right);
#pragma omp taskwait
  } else {
    split(pts, n, lo, lo + half, left);
    split(pts, n, lo + half, hi, right);
  }
}

BucketTree::BucketTree(const Eigen::Ref<const Positions>& x, const Eigen::VectorXd& m) {
  const auto n = static_cast<std::size_t>(x.cols());
  if (n == 0) throw std::invalid_argument("there are no particles");
  if (!x.allFinite()) throw std::invalid_argument("particle positions must be finite");
  // The padding lanes sit at 10³⁰⁰: a particle there would be their neighbour.
  if (!(x.cwiseAbs().maxCoeff() < 1e299))
    throw std::invalid_argument("particle coordinates must lie within ±1e299");
  std::vector<Point> pts(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<Eigen::Index>(i);
    pts[i] = Point{{x(0, c), x(1, c), x(2, c)}, static_cast<ParticleId>(i)};
  }
  const std::size_t padded = (n + kJ - 1) / kJ * kJ, nj = padded / kJ;
  m_nodes.resize(2 * nj - 1);
#pragma omp parallel if (n > kTaskGrain)  // below, split makes no tasks
#pragma omp single
  split(pts.data(), n, 0, static_cast<std::uint32_t>(nj), 0);
  m_order.resize(n);
  // Padding lanes far beyond any sample: d² to them overflows to +inf, which fails every d² < s² test,
  // and every product with a masked term stays finite (unlike NaN, 0·x is 0).
  const double far = 1e300;
  m_x.assign(padded, far);
  m_y.assign(padded, far);
  m_z.assign(padded, far);
  m_m.assign(padded, 0.0);
  const auto count = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static) if (n >= engine::kThreadsFrom)
  for (std::ptrdiff_t t = 0; t < count; ++t) {
    const auto s = static_cast<std::size_t>(t);
    const Point& p = pts[s];
    m_order[s] = p.id;
    m_x[s] = p.p[0];
    m_y[s] = p.p[1];
    m_z[s] = p.p[2];
    m_m[s] = m[static_cast<Eigen::Index>(p.id)];
  }
  for (std::size_t s = 0; s < n; ++s) m_totalMass += m_m[s];
  const std::size_t ni = (n + kI - 1) / kI;
  m_iBox.resize(ni);
  double p[3];
  const auto sorted = [&](std::size_t s) {  // a sorted particle's coordinates
    p[0] = m_x[s], p[1] = m_y[s], p[2] = m_z[s];
    return static_cast<const double*>(p);
  };
  for (std::size_t c = 0; c < ni; ++c) m_iBox[c] = boxOver(c * kI, std::min(n, (c + 1) * kI), sorted);
  for (int k = 0; k < 6; ++k) m_jBoxSoA[k].assign(nj + kJ, 0.0);
  for (std::size_t c = 0; c < nj; ++c) {
    const Box jb = boxOver(c * kJ, std::min(n, (c + 1) * kJ), sorted);
    for (int k = 0; k < 3; ++k) {
      m_jBoxSoA[k][c] = jb.lo[k];
      m_jBoxSoA[3 + k][c] = jb.hi[k];
    }
  }
  NodeArrays& na = m_nodeArrays;
  const std::size_t nn = m_nodes.size();
  for (auto& b : na.box) b.resize(nn);
  na.left.resize(nn);
  na.right.resize(nn);
  na.parent.assign(nn, -1);
  na.first.resize(nn);
  na.leafOf.resize(nj);
  for (std::size_t b = 0; b < nn; ++b) {
    const Node& node = m_nodes[b];
    for (int k = 0; k < 3; ++k) {
      na.box[k][b] = node.box.lo[k];
      na.box[3 + k][b] = node.box.hi[k];
    }
    na.left[b] = node.left;
    na.right[b] = node.right;
    na.first[b] = node.lo;
    if (node.left >= 0) {
      na.parent[static_cast<std::size_t>(node.left)] = static_cast<std::int32_t>(b);
      na.parent[static_cast<std::size_t>(node.right)] = static_cast<std::int32_t>(b);
    } else {
      na.leafOf[node.lo] = static_cast<std::int32_t>(b);
    }
  }
  na.wideLeafParent.assign(nj, 0);
  widen(0, -1);
}

// The 8-wide node for binary node b: its descendants three levels down (or the leaves met before), each a
// wide node of its own or a leaf (a root that is a leaf, for N ≤ 8, is its own node's one child).
std::int32_t BucketTree::widen(std::int32_t b, std::int32_t parent) {
  NodeArrays& na = m_nodeArrays;
  std::int32_t kids[8];
  int count = 1;
  kids[0] = b;
  for (int level = 0; level < 3; ++level) {
    std::int32_t next[8];
    int m = 0;
    for (int s = 0; s < count; ++s) {
      const Node& node = m_nodes[static_cast<std::size_t>(kids[s])];
      if (node.left < 0) {
        next[m++] = kids[s];
      } else {
        next[m++] = node.left;
        next[m++] = node.right;
      }
    }
    for (int s = 0; s < m; ++s) kids[s] = next[s];
    count = m;
  }
  const auto id = static_cast<std::int32_t>(na.wideChild.size() / 8);
  na.wideBox.resize(na.wideBox.size() + 48);
  na.wideChild.resize(na.wideChild.size() + 8);
  na.wideLo.resize(na.wideLo.size() + 8, 0);
  na.wideHi.resize(na.wideHi.size() + 8, 0);
  na.wideParent.push_back(parent);
  const Box& own = m_nodes[static_cast<std::size_t>(b)].box;
  na.wideOwnBox.insert(na.wideOwnBox.end(), {own.lo[0], own.lo[1], own.lo[2], own.hi[0], own.hi[1], own.hi[2]});
  constexpr double inf = std::numeric_limits<double>::infinity();
  for (int s = 0; s < 8; ++s) {
    const std::size_t at = static_cast<std::size_t>(id) * 48;
    const bool used = s < count;
    for (int k = 0; k < 3; ++k) {
      na.wideBox[at + 8 * static_cast<std::size_t>(k) + static_cast<std::size_t>(s)] =
          used ? m_nodes[static_cast<std::size_t>(kids[s])].box.lo[k] : inf;
      na.wideBox[at + 24 + 8 * static_cast<std::size_t>(k) + static_cast<std::size_t>(s)] =
          used ? m_nodes[static_cast<std::size_t>(kids[s])].box.hi[k] : -inf;
    }
  }
  for (int s = 0; s < 8; ++s) {
    std::int32_t c = cluster::kNoChild;
    if (s < count) {
      const Node& node = m_nodes[static_cast<std::size_t>(kids[s])];
      na.wideLo[static_cast<std::size_t>(id) * 8 + static_cast<std::size_t>(s)] = node.lo;
      na.wideHi[static_cast<std::size_t>(id) * 8 + static_cast<std::size_t>(s)] = node.hi;
      if (node.left < 0) {
        c = -1 - static_cast<std::int32_t>(node.lo);
        na.wideLeafParent[node.lo] = id;
      } else {
        c = widen(kids[s], id);
      }
    }
    na.wideChild[static_cast<std::size_t>(id) * 8 + static_cast<std::size_t>(s)] = c;
  }
  return id;
}


}  // namespace sphx
