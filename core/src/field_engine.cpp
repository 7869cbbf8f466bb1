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
#include "radix_sort.hpp"

namespace sphx {

using cluster::kI;
using cluster::kJ;

namespace {

// 21 bits per axis, interleaved.
std::uint64_t spread(std::uint64_t v) {
  v &= 0x1fffffULL;
  v = (v | (v << 32U)) & 0x1f00000000ffffULL;
  v = (v | (v << 16U)) & 0x1f0000ff0000ffULL;
  v = (v | (v << 8U)) & 0x100f00f00f00f00fULL;
  v = (v | (v << 4U)) & 0x10c30c30c30c30c3ULL;
  v = (v | (v << 2U)) & 0x1249249249249249ULL;
  return v;
}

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


BucketTree::BucketTree(const Eigen::Ref<const Positions>& x, const Eigen::VectorXd& m) {
  const auto n = static_cast<std::size_t>(x.cols());
  if (n == 0) throw std::invalid_argument("there are no particles");
  if (!x.allFinite()) throw std::invalid_argument("particle positions must be finite");
  const Vec3 lo = x.rowwise().minCoeff(), hi = x.rowwise().maxCoeff();
  const Vec3 scale = ((hi - lo).array().max(1e-300)).inverse() * 2097151.0;
  std::vector<std::uint64_t> key(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 q = (x.col(static_cast<Eigen::Index>(i)) - lo).cwiseProduct(scale);
    key[i] = spread(static_cast<std::uint64_t>(q.x())) | (spread(static_cast<std::uint64_t>(q.y())) << 1U) |
             (spread(static_cast<std::uint64_t>(q.z())) << 2U);
  }
  m_order.resize(n);
  std::iota(m_order.begin(), m_order.end(), ParticleId{0});
  detail::sortByKey(key, m_order);  // ties (coincident particles) by id
  const std::size_t padded = (n + kJ - 1) / kJ * kJ;
  // Padding lanes far beyond any sample: d² to them overflows to +inf, which fails every d² < s² test,
  // and every product with a masked term stays finite (unlike NaN, 0·x is 0).
  const double far = 1e300;
  m_x.assign(padded, far);
  m_y.assign(padded, far);
  m_z.assign(padded, far);
  m_m.assign(padded, 0.0);
  const auto count = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t t = 0; t < count; ++t) {
    const auto s = static_cast<std::size_t>(t);
    const auto i = static_cast<Eigen::Index>(m_order[s]);
    m_x[s] = x(0, i);
    m_y[s] = x(1, i);
    m_z[s] = x(2, i);
    m_m[s] = m[i];
  }
  for (std::size_t s = 0; s < n; ++s) m_totalMass += m_m[s];
  const std::size_t ni = (n + kI - 1) / kI, nj = padded / kJ;
  m_iBox.resize(ni);
  std::vector<Box> jBox(nj);
  for (std::size_t c = 0; c < ni; ++c) m_iBox[c] = boxOf(m_x, m_y, m_z, c * kI, std::min(n, (c + 1) * kI));
  for (std::size_t c = 0; c < nj; ++c) jBox[c] = boxOf(m_x, m_y, m_z, c * kJ, std::min(n, (c + 1) * kJ));
  for (int k = 0; k < 6; ++k) m_jBoxSoA[k].assign(nj + kJ, 0.0);
  for (std::size_t c = 0; c < nj; ++c)
    for (int k = 0; k < 3; ++k) {
      m_jBoxSoA[k][c] = jBox[c].lo[k];
      m_jBoxSoA[3 + k][c] = jBox[c].hi[k];
    }
  m_nodes.reserve(2 * nj);
  std::vector<std::uint64_t> firstKey(nj), lastKey(nj);
  for (std::size_t c = 0; c < nj; ++c) {
    firstKey[c] = key[c * kJ];
    lastKey[c] = key[std::min(n, (c + 1) * kJ) - 1];
  }
  build(0, static_cast<std::uint32_t>(nj), 63, firstKey, lastKey);
}

// A tree over consecutive j-clusters that splits where the Morton keys do (at the highest bit on which
// the range's keys differ: an octree cell halved along one axis), so its boxes are compact and hardly
// overlap even where the density changes by orders of magnitude; halving by count where a split would
// leave one side empty.
std::int32_t BucketTree::build(std::uint32_t lo, std::uint32_t hi, int bit, const std::vector<std::uint64_t>& firstKey,
                               const std::vector<std::uint64_t>& lastKey) {
  const auto id = static_cast<std::int32_t>(m_nodes.size());
  Box leaf{};
  for (int k = 0; k < 3; ++k) {
    leaf.lo[k] = m_jBoxSoA[k][lo];
    leaf.hi[k] = m_jBoxSoA[3 + k][lo];
  }
  m_nodes.push_back(Node{leaf, lo, hi, -1, -1});
  if (hi - lo == 1) return id;
  while (bit >= 0 && ((firstKey[lo] ^ lastKey[hi - 1]) >> static_cast<unsigned>(bit)) == 0U) --bit;
  std::uint32_t mid = lo + (hi - lo) / 2;
  if (bit >= 0) {
    const std::uint64_t mask = 1ULL << static_cast<unsigned>(bit);
    const auto at = static_cast<std::uint32_t>(
        std::partition_point(firstKey.begin() + lo, firstKey.begin() + hi, [mask](std::uint64_t k) { return (k & mask) == 0U; }) -
        firstKey.begin());
    if (at > lo && at < hi) mid = at;
  }
  const std::int32_t left = build(lo, mid, bit - 1, firstKey, lastKey);
  const std::int32_t right = build(mid, hi, bit - 1, firstKey, lastKey);
  Node& node = m_nodes[static_cast<std::size_t>(id)];
  node.left = left;
  node.right = right;
  node.box = merged(m_nodes[static_cast<std::size_t>(left)].box, m_nodes[static_cast<std::size_t>(right)].box);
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
#pragma omp parallel for schedule(static)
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
                             const WorkControl& control, KernelKind kernel) {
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
  const PairLists lists = buildPairLists(
      tree, arrays,
      [&](std::size_t c) {
        double h = 0.0;
        for (std::size_t s = c * kI; s < std::min(n, (c + 1) * kI); ++s) h = std::max(h, hSorted[s]);
        return zeta * h;
      },
      uniform, control);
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
