#include "sphx/field_engine.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <stdexcept>

#include "field_engine_internal.hpp"

namespace sphx {

using cluster::kI;
using cluster::kJ;

namespace {

using Box = BucketTree::Box;

Box boxOf(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z, std::size_t lo,
          std::size_t hi) {
  Box b{{x[lo], y[lo], z[lo]}, {x[lo], y[lo], z[lo]}};
  for (std::size_t s = lo + 1; s < hi; ++s) {
    const double p[3] = {x[s], y[s], z[s]};
    for (int k = 0; k < 3; ++k) {
      b.lo[k] = std::min(b.lo[k], p[k]);
      b.hi[k] = std::max(b.hi[k], p[k]);
    }
  }
  return b;
}
// Σ_k max(0, a.lo_k − low_k, high_k − a.hi_k)²: how far outside box a the faces low and high lie.
inline double outside2(const Box& a, const double* low, const double* high) {
  double d2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double gap = std::max(0.0, std::max(a.lo[k] - low[k], high[k] - a.hi[k]));
    d2 += gap * gap;
  }
  return d2;
}
// The smallest distance² between boxes a and b: b's near faces.
inline double boxDistance2(const Box& a, const Box& b) { return outside2(a, b.hi, b.lo); }
// The largest distance² from box a of any point in box b: per axis the farther of b's two faces.
inline double farthestGap2(const Box& a, const Box& b) { return outside2(a, b.lo, b.hi); }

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

Box boxOfPoints(const Point* a, std::size_t count) {
  Box b{{a[0].p[0], a[0].p[1], a[0].p[2]}, {a[0].p[0], a[0].p[1], a[0].p[2]}};
  for (std::size_t s = 1; s < count; ++s)
    for (int k = 0; k < 3; ++k) {
      b.lo[k] = std::min(b.lo[k], a[s].p[k]);
      b.hi[k] = std::max(b.hi[k], a[s].p[k]);
    }
  return b;
}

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
  const Box box = boxOfPoints(a, count);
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
  if (x.size() > 0 && !(x.cwiseAbs().maxCoeff() < 1e299))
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
  for (std::size_t c = 0; c < ni; ++c) m_iBox[c] = boxOf(m_x, m_y, m_z, c * kI, std::min(n, (c + 1) * kI));
  for (int k = 0; k < 6; ++k) m_jBoxSoA[k].assign(nj + kJ, 0.0);
  for (std::size_t c = 0; c < nj; ++c) {
    const Box jb = boxOf(m_x, m_y, m_z, c * kJ, std::min(n, (c + 1) * kJ));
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
  if (nn > 1) {
    widen(0, -1);
  } else {  // one j-cluster: a root with one leaf
    na.wideBox.assign(48, 0.0);
    for (int s = 0; s < 8; ++s)
      for (int k = 0; k < 3; ++k) {
        na.wideBox[8 * k + s] = s == 0 ? m_nodes[0].box.lo[k] : std::numeric_limits<double>::infinity();
        na.wideBox[24 + 8 * k + s] = s == 0 ? m_nodes[0].box.hi[k] : -std::numeric_limits<double>::infinity();
      }
    na.wideChild.assign(8, cluster::kNoChild);
    na.wideChild[0] = -1;  // leaf 0
    na.wideParent.assign(1, -1);
    na.wideOwnBox = {m_nodes[0].box.lo[0], m_nodes[0].box.lo[1], m_nodes[0].box.lo[2],
                     m_nodes[0].box.hi[0], m_nodes[0].box.hi[1], m_nodes[0].box.hi[2]};
  }
}

// The 8-wide node for binary node b (internal): its descendants three levels down (or the leaves met
// before), each a wide node of its own or a leaf.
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

void BucketTree::jRangesNear(const Box& a, double radius, std::vector<std::uint32_t>& out, std::uint32_t from) const {
  const double r2 = radius * radius;
  std::int32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = m_nodes[static_cast<std::size_t>(stack[--top])];
    if (node.hi <= from || !(boxDistance2(a, node.box) < r2)) continue;
    // A node wholly within reach gives its whole range at once (its leaves would all pass), which spares
    // the walk through the inside of the reach, where most of the particles are.
    if (node.left < 0 || farthestGap2(a, node.box) < r2) {
      const std::uint32_t lo = std::max(node.lo, from);
      if (!out.empty() && out.back() == lo) {
        out.back() = node.hi;  // adjacent along the curve: one longer contiguous run
      } else {
        out.push_back(lo);
        out.push_back(node.hi);
      }
      continue;
    }
    stack[top++] = node.right;  // left first, so ranges come out in curve order
    stack[top++] = node.left;
  }
}

namespace engine {

namespace {

// The per-particle results in curve order, to the original order.
WholeField fromCurveOrder(const BucketTree& tree, const std::vector<double>& hSorted, const std::vector<double>& rho,
                          const std::vector<std::uint32_t>& count, const std::vector<double>& gx,
                          const std::vector<double>& gy, const std::vector<double>& gz) {
  const std::size_t n = tree.size();
  WholeField out;
  out.h = toOriginalOrder(tree, std::vector<double>(hSorted.begin(), hSorted.begin() + static_cast<std::ptrdiff_t>(n)));
  out.rho = toOriginalOrder(tree, rho);
  out.neighbours = toOriginalOrder(tree, count);
  out.field.resize(3, static_cast<Eigen::Index>(n));
  const auto nn = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static) if (n >= kThreadsFrom)
  for (std::ptrdiff_t t = 0; t < nn; ++t) {
    const auto s = static_cast<std::size_t>(t);
    out.field.col(tree.order()[s]) = Vec3(gx[s], gy[s], gz[s]);
  }
  return out;
}

// The i-clusters of chunk q.
struct ChunkRange {
  std::size_t lo, hi;
};
ChunkRange chunkRange(std::size_t q, std::size_t nc) {
  const std::size_t lo = q * PairLists::kChunk;
  return {lo, std::min(nc, lo + PairLists::kChunk)};
}

// Gather form, any h per particle: each particle sums its own terms over its list.
void gatherPasses(const BucketTree& tree, const Polytrope& eos, const cluster::Arrays& arrays, const PairLists& lists,
                  std::vector<double>& a, std::vector<double>& rho, std::vector<std::uint32_t>& count,
                  std::vector<double>& gx, std::vector<double>& gy, std::vector<double>& gz,
                  const WorkControl& control, KernelKind kernel) {
  const cluster::Kernels& k = cluster::kernels(static_cast<int>(kernel));
  const std::size_t n = tree.size(), nc = tree.iClusters();
  const auto chunks = static_cast<std::ptrdiff_t>(lists.chunks());
  const double invPi = kernelConstants(kernel).norm;  // σ: 1/π for eq. (2)
  CancelPoll density(control, "density", lists.chunks()), force(control, "force", lists.chunks());
#pragma omp parallel
  {
#pragma omp for schedule(dynamic, 2)
    for (std::ptrdiff_t q = 0; q < chunks; ++q) {
      density.run([&] {
        const ChunkRange cr = chunkRange(static_cast<std::size_t>(q), nc);
        for (std::size_t c = cr.lo; c < cr.hi; ++c) {
          double sum[kI], cnt[kI];
          k.density(arrays, c, lists.of(c), lists.count[c], sum, cnt);
          for (std::size_t l = 0; l < kI && c * kI + l < n; ++l) {
            const std::size_t s = c * kI + l;
            const double ih = arrays.ih[s];
            rho[s] = sum[l] * invPi * ih * ih * ih;  // eq. (4), self term included
            a[s] = eos.pressureOverRhoSquared(rho[s]);
            count[s] = static_cast<std::uint32_t>(cnt[l]) - 1;  // others: the particle itself is in its list
          }
        }
      });
    }
  }
  density.finish();
#pragma omp parallel
  {
#pragma omp for schedule(dynamic, 2)
    for (std::ptrdiff_t q = 0; q < chunks; ++q) {
      force.run([&] {
        const ChunkRange cr = chunkRange(static_cast<std::size_t>(q), nc);
        for (std::size_t c = cr.lo; c < cr.hi; ++c) {
          double g[kI][3];
          k.force(arrays, c, lists.of(c), lists.count[c], g);
          for (std::size_t l = 0; l < kI && c * kI + l < n; ++l) {
            const std::size_t s = c * kI + l;
            const double ih = arrays.ih[s];
            const double scale = invPi * ih * ih * ih * ih * ih;  // ∂W/∂r / r = σ g(v)/h⁵
            gx[s] = g[l][0] * scale;
            gy[s] = g[l][1] * scale;
            gz[s] = g[l][2] * scale;
          }
        }
      });
    }
  }
  force.finish();
}

// Symmetric form, one h for all: each pair once, added to both sides. The chunks are cut into `parts`
// consecutive parts of about equal work, each with its own accumulators for the j side and worked
// through in order by one thread; the parts' sums are added in a fixed order. So the bits do not
// depend on the thread count (nor on which thread takes which part).
// 8 parts (finer load balance on 2 threads) while their accumulators stay small, 4 beyond; a function
// of N alone, never of the thread count.
std::size_t partsFor(std::size_t padded) { return padded <= (std::size_t{1} << 19) ? 8 : 4; }

void symmetricPasses(const BucketTree& tree, const Polytrope& eos, const cluster::Arrays& arrays,
                     const PairLists& lists, std::vector<double>& a, std::vector<double>& rho,
                     std::vector<std::uint32_t>& count, std::vector<double>& gx, std::vector<double>& gy,
                     std::vector<double>& gz, const WorkControl& control, KernelKind kernel) {
  const cluster::Kernels& k = cluster::kernels(static_cast<int>(kernel));
  const KernelConstants kc = kernelConstants(kernel);
  const std::size_t n = tree.size(), np = tree.padded(), nc = tree.iClusters(), chunks = lists.chunks();
  const std::size_t kParts = partsFor(np);
  std::vector<std::size_t> cut(kParts + 1, chunks);
  {
    std::vector<double> work(chunks + 1, 0.0);
    for (std::size_t q = 0; q < chunks; ++q) {
      const ChunkRange cr = chunkRange(q, nc);
      double w = 0.0;
      for (std::size_t c = cr.lo; c < cr.hi; ++c) w += lists.count[c];
      work[q + 1] = work[q] + w;
    }
    cut[0] = 0;
    for (std::size_t p = 1; p < kParts; ++p) {
      const double goal = work[chunks] * static_cast<double>(p) / static_cast<double>(kParts);
      cut[p] = std::max(cut[p - 1], static_cast<std::size_t>(std::lower_bound(work.begin(), work.end(), goal) - work.begin()));
      cut[p] = std::min(cut[p], chunks);
    }
  }
  std::vector<double> acc(kParts * 3 * np);
  auto part = [&](std::size_t p, std::size_t field) { return acc.data() + (p * 3 + field) * np; };
  const double invPi = kc.norm;  // σ: 1/π for eq. (2)
  const double ih = arrays.ih[0];
  const auto parts = static_cast<std::ptrdiff_t>(kParts);
  CancelPoll density(control, "density", kParts), force(control, "force", kParts);
#pragma omp parallel
  {
#pragma omp for schedule(dynamic, 1)
    for (std::ptrdiff_t pp = 0; pp < parts; ++pp) {
      density.run([&] {
        const auto p = static_cast<std::size_t>(pp);
        double* jr = part(p, 0);  // zero from the allocation
        double* jc = part(p, 1);
        for (std::size_t q = cut[p]; q < cut[p + 1]; ++q) {
          const ChunkRange cr = chunkRange(q, nc);
          for (std::size_t c = cr.lo; c < cr.hi; ++c) {
            double sum[kI], cnt[kI];
            k.densitySym(arrays, c, lists.of(c), lists.count[c], jr, jc, sum, cnt);
            for (std::size_t l = 0; l < kI; ++l) {
              jr[c * kI + l] += sum[l];
              jc[c * kI + l] += cnt[l];
            }
          }
        }
      });
    }
#pragma omp for schedule(static)
    for (std::size_t s = 0; s < n; ++s) {
      double r = arrays.m[s] * kc.f0, cnt = 0.0;  // the self term m f(0) (× 1 for eq. (2): exact)
      for (std::size_t p = 0; p < kParts; ++p) {
        r += part(p, 0)[s];
        cnt += part(p, 1)[s];
      }
      rho[s] = r * invPi * ih * ih * ih;  // eq. (4)
      a[s] = eos.pressureOverRhoSquared(rho[s]);
      count[s] = static_cast<std::uint32_t>(cnt);
    }
  }
  density.finish();
#pragma omp parallel
  {
#pragma omp for schedule(dynamic, 1)
    for (std::ptrdiff_t pp = 0; pp < parts; ++pp) {
      force.run([&] {
        const auto p = static_cast<std::size_t>(pp);
        double* fx = part(p, 0);
        double* fy = part(p, 1);
        double* fz = part(p, 2);
        std::fill(fx, fx + np, 0.0);
        std::fill(fy, fy + np, 0.0);
        std::fill(fz, fz + np, 0.0);
        for (std::size_t q = cut[p]; q < cut[p + 1]; ++q) {
          const ChunkRange cr = chunkRange(q, nc);
          for (std::size_t c = cr.lo; c < cr.hi; ++c) {
            double g[kI][3];
            k.forceSym(arrays, c, lists.of(c), lists.count[c], fx, fy, fz, g);
            for (std::size_t l = 0; l < kI; ++l) {
              fx[c * kI + l] += g[l][0];
              fy[c * kI + l] += g[l][1];
              fz[c * kI + l] += g[l][2];
            }
          }
        }
      });
    }
    const double scale = invPi * ih * ih * ih * ih * ih;  // ∂W/∂r / r = σ g(v)/h⁵
#pragma omp for schedule(static)
    for (std::size_t s = 0; s < n; ++s) {
      double sx = 0.0, sy = 0.0, sz = 0.0;
      for (std::size_t p = 0; p < kParts; ++p) {
        sx += part(p, 0)[s];
        sy += part(p, 1)[s];
        sz += part(p, 2)[s];
      }
      gx[s] = sx * scale;
      gy[s] = sy * scale;
      gz[s] = sz * scale;
    }
  }
  force.finish();
}

}  // namespace

WholeField fieldInCurveOrder(const BucketTree& tree, const Polytrope& eos, const std::vector<double>& hSorted,
                             const WorkControl& control, KernelKind kernel, const PairLists* given) {
  const std::size_t n = tree.size(), np = tree.padded();
  const double zeta = kernelConstants(kernel).support;
  std::vector<double> ih(np, 0.0), s2(np, 0.0), a(np, 0.0), rho(n), gx(n), gy(n), gz(n);
  std::vector<std::uint32_t> count(n);
  for (std::size_t s = 0; s < n; ++s) {
    ih[s] = 1.0 / hSorted[s];
    s2[s] = (zeta * hSorted[s]) * (zeta * hSorted[s]);
  }
  const bool uniform = std::all_of(hSorted.begin(), hSorted.begin() + static_cast<std::ptrdiff_t>(n),
                                   [&](double v) { return v == hSorted[0]; });
  if (uniform) {  // padding lanes as every other: the symmetric kernels read one ih and s2 per cluster
    std::fill(ih.begin() + static_cast<std::ptrdiff_t>(n), ih.end(), ih[0]);
    std::fill(s2.begin() + static_cast<std::ptrdiff_t>(n), s2.end(), s2[0]);
  }
  const cluster::Arrays arrays{tree.x().data(), tree.y().data(), tree.z().data(), tree.m().data(),
                               a.data(),        ih.data(),       s2.data()};
  // Each i-cluster's reach: the support of its largest h.
  PairLists built;
  if (given == nullptr || uniform)
    built = buildPairLists(
        tree, arrays,
        [&](std::size_t c) {
          double h = 0.0;
          for (std::size_t s = c * kI; s < std::min(n, (c + 1) * kI); ++s) h = std::max(h, hSorted[s]);
          return zeta * h;
        },
        uniform, control);
  const PairLists& lists = given == nullptr || uniform ? built : *given;
  if (uniform)
    symmetricPasses(tree, eos, arrays, lists, a, rho, count, gx, gy, gz, control, kernel);
  else
    gatherPasses(tree, eos, arrays, lists, a, rho, count, gx, gy, gz, control, kernel);
  return fromCurveOrder(tree, hSorted, rho, count, gx, gy, gz);
}

}  // namespace engine

WholeField wholeField(const BucketTree& tree, const Polytrope& eos, std::vector<double> h, const WorkControl& control,
                      KernelKind kernel) {
  const std::size_t n = tree.size();
  if (h.size() != n) throw std::invalid_argument("wholeField: one h per particle is needed");
  std::vector<double> hs(n);
  for (std::size_t s = 0; s < n; ++s) hs[s] = h[tree.order()[s]];
  WholeField out = engine::fieldInCurveOrder(tree, eos, hs, control, kernel);
  out.h = std::move(h);  // the caller's values, bit for bit
  return out;
}

const char* wholeFieldIsa() { return cluster::kernels().name; }

}  // namespace sphx
