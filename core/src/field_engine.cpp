#include "sphx/field_engine.hpp"

#include "field_engine_internal.hpp"
#include "radix_sort.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <omp.h>
#include <stdexcept>
#include <string>

namespace sphx {

using engine::inOriginalOrder;
using engine::splineF;
using engine::splineGOverV;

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

// Σ_k max(0, a.min_k − low_k, high_k − a.max_k)²: how far outside box a the faces low and high lie.
inline double outside2(const BucketTree::Node& a, const double* low, const double* high) {
  double d2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double gap = std::max(0.0, std::max(a.min[k] - low[k], high[k] - a.max[k]));
    d2 += gap * gap;
  }
  return d2;
}
// The smallest distance² between boxes a and b: b's near faces.
inline double boxDistance2(const BucketTree::Node& a, const BucketTree::Node& b) { return outside2(a, b.max, b.min); }
// The largest distance² from box a of any point in box b: per axis the farther of b's two faces.
inline double farthestGap2(const BucketTree::Node& a, const BucketTree::Node& b) { return outside2(a, b.min, b.max); }

}  // namespace

BucketTree::BucketTree(const Positions& x, const Eigen::VectorXd& m, std::size_t bucketSize) {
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
  std::vector<std::uint64_t> sortedKey = std::move(key);
  detail::sortByKey(sortedKey, m_order);  // ties (coincident particles) by id
  m_x.resize(n);
  m_y.resize(n);
  m_z.resize(n);
  m_m.resize(n);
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
  m_nodes.reserve(4 * n / std::max<std::size_t>(bucketSize, 1) + 4);
  build(0, static_cast<std::uint32_t>(n), 62, sortedKey, std::max<std::size_t>(bucketSize, 1));
}

std::int32_t BucketTree::build(std::uint32_t lo, std::uint32_t hi, int bit, const std::vector<std::uint64_t>& keys,
                               std::size_t bucketSize) {
  // Split at the highest bit on which the range's keys differ: an octree cell, halved along one axis.
  while (bit >= 0 && hi - lo > bucketSize && ((keys[lo] ^ keys[hi - 1]) >> static_cast<unsigned>(bit)) == 0U) --bit;
  const auto id = static_cast<std::int32_t>(m_nodes.size());
  m_nodes.push_back(Node{lo, hi, -1, -1, {}, {}});
  if (hi - lo <= bucketSize || bit < 0) {
    Node& node = m_nodes.back();
    node.min[0] = *std::min_element(m_x.begin() + lo, m_x.begin() + hi);
    node.min[1] = *std::min_element(m_y.begin() + lo, m_y.begin() + hi);
    node.min[2] = *std::min_element(m_z.begin() + lo, m_z.begin() + hi);
    node.max[0] = *std::max_element(m_x.begin() + lo, m_x.begin() + hi);
    node.max[1] = *std::max_element(m_y.begin() + lo, m_y.begin() + hi);
    node.max[2] = *std::max_element(m_z.begin() + lo, m_z.begin() + hi);
    m_buckets.push_back(id);
    return id;
  }
  const std::uint64_t mask = 1ULL << static_cast<unsigned>(bit);
  const auto split = static_cast<std::uint32_t>(
      std::partition_point(keys.begin() + lo, keys.begin() + hi, [mask](std::uint64_t k) { return (k & mask) == 0U; }) -
      keys.begin());
  const std::int32_t left = build(lo, split, bit - 1, keys, bucketSize);
  const std::int32_t right = build(split, hi, bit - 1, keys, bucketSize);
  Node& node = m_nodes[static_cast<std::size_t>(id)];
  node.left = left;
  node.right = right;
  for (int k = 0; k < 3; ++k) {
    node.min[k] = std::min(m_nodes[static_cast<std::size_t>(left)].min[k], m_nodes[static_cast<std::size_t>(right)].min[k]);
    node.max[k] = std::max(m_nodes[static_cast<std::size_t>(left)].max[k], m_nodes[static_cast<std::size_t>(right)].max[k]);
  }
  return id;
}

void BucketTree::rangesNear(std::int32_t bucket, double radius, std::vector<std::uint32_t>& ranges,
                            std::uint32_t from) const {
  ranges.clear();
  const Node& a = m_nodes[static_cast<std::size_t>(bucket)];
  const double r2 = radius * radius;
  std::int32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = m_nodes[static_cast<std::size_t>(stack[--top])];
    if (node.hi <= from || boxDistance2(a, node) >= r2) continue;
    // A node wholly within reach gives its whole range at once (its leaves would all pass), which spares
    // the walk through the inside of the reach, where most of the particles are.
    if (node.left < 0 || farthestGap2(a, node) < r2) {
      const std::uint32_t lo = std::max(node.lo, from);
      if (!ranges.empty() && ranges.back() == lo) {
        ranges.back() = node.hi;  // adjacent along the curve: one longer contiguous run
      } else {
        ranges.push_back(lo);
        ranges.push_back(node.hi);
      }
      continue;
    }
    stack[top++] = node.right;  // left first, so ranges come out in curve order
    stack[top++] = node.left;
  }
}

namespace {

// Σ_j m_j f(r_ij/h) and the count of j with r_ij < 2h over a contiguous run, f of eq. (2).
__attribute__((target_clones("avx512f", "avx2", "arch=x86-64-v2", "default"))) void densityRun(
    double xi, double yi, double zi, double ih, double support2, const double* x, const double* y,
    const double* z, const double* m, std::uint32_t lo, std::uint32_t hi, double& sumOut, std::uint32_t& countOut) {
  double sum = 0.0;
  double count = 0.0;  // a double, so the whole loop runs in one vector type
  for (std::uint32_t j = lo; j < hi; ++j) {
    const double dx = xi - x[j], dy = yi - y[j], dz = zi - z[j];
    const double d2 = dx * dx + dy * dy + dz * dz;
    const double in = d2 < support2 ? 1.0 : 0.0;
    sum += in * (m[j] * splineF(std::sqrt(d2) * ih));
    count += in;
  }
  sumOut += sum;
  countOut += static_cast<std::uint32_t>(count);
}

// Σ_j m_j (A_i + A_j) g(r_ij/h) (x_i − x_j) with g = f'(v)/v, A = P/ρ².
__attribute__((target_clones("avx512f", "avx2", "arch=x86-64-v2", "default"))) void forceRun(
    double xi, double yi, double zi, double ai, double ih, double support2, const double* x, const double* y,
    const double* z, const double* m, const double* a, std::uint32_t lo, std::uint32_t hi, double out[3]) {
  double sx = 0.0, sy = 0.0, sz = 0.0;
  for (std::uint32_t j = lo; j < hi; ++j) {
    const double dx = xi - x[j], dy = yi - y[j], dz = zi - z[j];
    const double d2 = dx * dx + dy * dy + dz * dz;
    const double w = (d2 < support2 ? 1.0 : 0.0) * (m[j] * (ai + a[j]) * splineGOverV(std::sqrt(d2) * ih));
    sx += w * dx;
    sy += w * dy;
    sz += w * dz;
  }
  out[0] += sx;
  out[1] += sy;
  out[2] += sz;
}

// The symmetric forms for one h shared by all particles: each pair is visited once, from the particle
// earlier along the curve, and its term is added to both sides (j's share into accumulators).
__attribute__((target_clones("avx512f", "avx2", "arch=x86-64-v2", "default"))) void densityRunSym(
    double xi, double yi, double zi, double mi, double ih, double support2, const double* __restrict x,
    const double* __restrict y, const double* __restrict z, const double* __restrict m, std::uint32_t lo,
    std::uint32_t hi, double* __restrict rhoAcc, double* __restrict countAcc, double& sumOut, double& countOut) {
  double sum = 0.0;
  double count = 0.0;
  for (std::uint32_t j = lo; j < hi; ++j) {
    const double dx = xi - x[j], dy = yi - y[j], dz = zi - z[j];
    const double d2 = dx * dx + dy * dy + dz * dz;
    const double in = d2 < support2 ? 1.0 : 0.0;
    const double f = in * splineF(std::sqrt(d2) * ih);
    sum += m[j] * f;
    count += in;
    rhoAcc[j] += mi * f;
    countAcc[j] += in;
  }
  sumOut += sum;
  countOut += count;
}

__attribute__((target_clones("avx512f", "avx2", "arch=x86-64-v2", "default"))) void forceRunSym(
    double xi, double yi, double zi, double mi, double ai, double ih, double support2, const double* __restrict x,
    const double* __restrict y, const double* __restrict z, const double* __restrict m, const double* __restrict a,
    std::uint32_t lo, std::uint32_t hi, double* __restrict gx, double* __restrict gy, double* __restrict gz,
    double out[3]) {
  double sx = 0.0, sy = 0.0, sz = 0.0;
  for (std::uint32_t j = lo; j < hi; ++j) {
    const double dx = xi - x[j], dy = yi - y[j], dz = zi - z[j];
    const double d2 = dx * dx + dy * dy + dz * dz;
    const double c = (d2 < support2 ? 1.0 : 0.0) * ((ai + a[j]) * splineGOverV(std::sqrt(d2) * ih));
    const double ci = m[j] * c, cj = mi * c;
    sx += ci * dx;
    sy += ci * dy;
    sz += ci * dz;
    gx[j] -= cj * dx;
    gy[j] -= cj * dy;
    gz[j] -= cj * dz;
  }
  out[0] += sx;
  out[1] += sy;
  out[2] += sz;
}

}  // namespace

namespace {

// One bucket's candidates gathered into contiguous arrays: the bucket's own particles first, then every
// later particle within reach, so each of its particles runs one long vector loop over j > i.
struct Candidates {
  std::vector<std::uint32_t> index;
  std::vector<double> x, y, z, m, a, acc0, acc1, acc2;

  // pa: the A = P/ρ² of every particle, or null; accumulate: zero the per-candidate sums (symmetric use).
  void gather(const BucketTree& tree, const std::vector<std::uint32_t>& ranges, const std::vector<double>* pa,
              bool accumulate) {
    index.clear();
    for (std::size_t r = 0; r < ranges.size(); r += 2)
      for (std::uint32_t j = ranges[r]; j < ranges[r + 1]; ++j) index.push_back(j);
    const std::size_t c = index.size();
    for (auto* v : {&x, &y, &z, &m, &a}) v->resize(c);
    if (accumulate)
      for (auto* v : {&acc0, &acc1, &acc2}) v->assign(c, 0.0);
    for (std::size_t k = 0; k < c; ++k) {
      const std::uint32_t j = index[k];
      x[k] = tree.x()[j];
      y[k] = tree.y()[j];
      z[k] = tree.z()[j];
      m[k] = tree.m()[j];
      a[k] = pa != nullptr ? (*pa)[j] : 0.0;
    }
  }
};

// One h for every particle: pairs visited once (symmetric forms), per-thread accumulators reduced after.
void wholeFieldUniform(const BucketTree& tree, const Polytrope& eos, double h, std::vector<double>& rho,
                       std::vector<double>& a, std::vector<double>& gx, std::vector<double>& gy,
                       std::vector<double>& gz, std::vector<std::uint32_t>& count) {
  const std::size_t n = tree.size();
  const auto& nodes = tree.nodes();
  // Work units sized to the kernel: nodes no wider than h (at least the tree's buckets).
  const std::vector<std::int32_t> buckets = tree.cover([h](std::int32_t) { return h; });
  const double ih = 1.0 / h;
  const double support2 = (2.0 * h) * (2.0 * h);
  std::vector<std::vector<double>> accRho, accCount, accX, accY, accZ;
  std::vector<std::vector<std::uint32_t>> bucketRanges(buckets.size());
#pragma omp parallel
  {
#pragma omp single
    {
      const auto threads = static_cast<std::size_t>(omp_get_num_threads());
      for (auto* acc : {&accRho, &accCount, &accX, &accY, &accZ}) acc->assign(threads, std::vector<double>(n, 0.0));
    }
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    Candidates cand;
#pragma omp for schedule(static, 1)  // a fixed bucket-to-thread map: the same bits every run
    for (std::size_t b = 0; b < buckets.size(); ++b) {
      const auto& node = nodes[static_cast<std::size_t>(buckets[b])];
      std::vector<std::uint32_t>& ranges = bucketRanges[b];
      tree.rangesNear(buckets[b], 2.0 * h, ranges, node.lo);  // earlier particles visited these pairs already
      cand.gather(tree, ranges, nullptr, true);
      const std::size_t c = cand.index.size();
      for (std::uint32_t q = 0; q < node.hi - node.lo; ++q) {
        double sum = cand.m[q], cnt = 0.0;  // the self term, f(0) = 1
        densityRunSym(cand.x[q], cand.y[q], cand.z[q], cand.m[q], ih, support2, cand.x.data(), cand.y.data(),
                      cand.z.data(), cand.m.data(), q + 1, static_cast<std::uint32_t>(c), cand.acc0.data(),
                      cand.acc1.data(), sum, cnt);
        cand.acc0[q] += sum;
        cand.acc1[q] += cnt;
      }
      double* rhoAcc = accRho[t].data();
      double* countAcc = accCount[t].data();
      for (std::size_t k = 0; k < c; ++k) {
        rhoAcc[cand.index[k]] += cand.acc0[k];
        countAcc[cand.index[k]] += cand.acc1[k];
      }
    }
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      double r = 0.0, cnt = 0.0;
      for (std::size_t k = 0; k < accRho.size(); ++k) {
        r += accRho[k][i];
        cnt += accCount[k][i];
      }
      rho[i] = r * std::numbers::inv_pi * ih * ih * ih;  // eq. (4)
      a[i] = eos.pressureOverRhoSquared(rho[i]);
      count[i] = static_cast<std::uint32_t>(cnt);
    }
#pragma omp for schedule(static, 1)  // a fixed bucket-to-thread map: the same bits every run
    for (std::size_t b = 0; b < buckets.size(); ++b) {
      const auto& node = nodes[static_cast<std::size_t>(buckets[b])];
      cand.gather(tree, bucketRanges[b], &a, true);
      const std::size_t c = cand.index.size();
      for (std::uint32_t q = 0; q < node.hi - node.lo; ++q) {
        double s3[3] = {0.0, 0.0, 0.0};
        forceRunSym(cand.x[q], cand.y[q], cand.z[q], cand.m[q], cand.a[q], ih, support2, cand.x.data(), cand.y.data(),
                    cand.z.data(), cand.m.data(), cand.a.data(), q + 1, static_cast<std::uint32_t>(c), cand.acc0.data(),
                    cand.acc1.data(), cand.acc2.data(), s3);
        cand.acc0[q] += s3[0];
        cand.acc1[q] += s3[1];
        cand.acc2[q] += s3[2];
      }
      double* fx = accX[t].data();
      double* fy = accY[t].data();
      double* fz = accZ[t].data();
      for (std::size_t k = 0; k < c; ++k) {
        fx[cand.index[k]] += cand.acc0[k];
        fy[cand.index[k]] += cand.acc1[k];
        fz[cand.index[k]] += cand.acc2[k];
      }
    }
    const double scale = std::numbers::inv_pi * ih * ih * ih * ih * ih;  // ∂W/∂r / r = g(v)/(π h⁵)
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      double sx = 0.0, sy = 0.0, sz = 0.0;
      for (std::size_t k = 0; k < accX.size(); ++k) {
        sx += accX[k][i];
        sy += accY[k][i];
        sz += accZ[k][i];
      }
      gx[i] = sx * scale;
      gy[i] = sy * scale;
      gz[i] = sz * scale;
    }
  }
}

// Per-particle h (gather form): each particle sums over the candidates of its bucket with its own h.
void wholeFieldGather(const BucketTree& tree, const Polytrope& eos, const std::vector<double>& hs,
                      std::vector<double>& rho, std::vector<double>& a, std::vector<double>& gx,
                      std::vector<double>& gy, std::vector<double>& gz, std::vector<std::uint32_t>& count) {
  const auto& nodes = tree.nodes();
  // Work units sized to the kernel: the largest nodes no wider than their smallest h (children come
  // after their parent in `nodes`, so one backward sweep gives every node's smallest h).
  std::vector<double> hMin(nodes.size());
  for (std::size_t id = nodes.size(); id-- > 0;) {
    const auto& nd = nodes[id];
    hMin[id] = nd.left < 0 ? *std::min_element(hs.begin() + nd.lo, hs.begin() + nd.hi)
                           : std::min(hMin[static_cast<std::size_t>(nd.left)], hMin[static_cast<std::size_t>(nd.right)]);
  }
  const std::vector<std::int32_t> buckets =
      tree.cover([&hMin](std::int32_t id) { return hMin[static_cast<std::size_t>(id)]; });
  std::vector<std::vector<std::uint32_t>> bucketRanges(buckets.size());
#pragma omp parallel
  {
    Candidates cand;
    for (int pass = 0; pass < 2; ++pass) {
#pragma omp for schedule(dynamic, 2)
      for (std::size_t b = 0; b < buckets.size(); ++b) {
        const auto& node = nodes[static_cast<std::size_t>(buckets[b])];
        if (pass == 0)
          tree.rangesNear(buckets[b], 2.0 * *std::max_element(hs.begin() + node.lo, hs.begin() + node.hi),
                          bucketRanges[b]);
        cand.gather(tree, bucketRanges[b], pass == 0 ? nullptr : &a, false);
        const auto c = static_cast<std::uint32_t>(cand.index.size());
        for (std::uint32_t i = node.lo; i < node.hi; ++i) {
          const double ih = 1.0 / hs[i];
          const double support2 = (2.0 * hs[i]) * (2.0 * hs[i]);
          if (pass == 0) {
            double sum = 0.0;
            std::uint32_t k = 0;
            densityRun(tree.x()[i], tree.y()[i], tree.z()[i], ih, support2, cand.x.data(), cand.y.data(),
                       cand.z.data(), cand.m.data(), 0, c, sum, k);
            rho[i] = sum * std::numbers::inv_pi * ih * ih * ih;  // eq. (4), self term included
            a[i] = eos.pressureOverRhoSquared(rho[i]);
            count[i] = k - 1;
          } else {
            double s3[3] = {0.0, 0.0, 0.0};
            forceRun(tree.x()[i], tree.y()[i], tree.z()[i], a[i], ih, support2, cand.x.data(), cand.y.data(),
                     cand.z.data(), cand.m.data(), cand.a.data(), 0, c, s3);
            const double scale = std::numbers::inv_pi * ih * ih * ih * ih * ih;  // ∂W/∂r / r = g(v)/(π h⁵)
            gx[i] = s3[0] * scale;
            gy[i] = s3[1] * scale;
            gz[i] = s3[2] * scale;
          }
        }
      }
    }
  }
}

}  // namespace

WholeField wholeField(const BucketTree& tree, const Polytrope& eos, std::vector<double> h) {
  const std::size_t n = tree.size();
  if (h.size() != n) throw std::invalid_argument("wholeField: one h per particle is needed");
  std::vector<double> hs(n), rho(n), a(n), gx(n), gy(n), gz(n);
  std::vector<std::uint32_t> count(n);
  for (std::size_t s = 0; s < n; ++s) hs[s] = h[tree.order()[s]];
  const bool uniform = std::all_of(h.begin(), h.end(), [&h](double v) { return v == h[0]; });
  if (uniform)
    wholeFieldUniform(tree, eos, h[0], rho, a, gx, gy, gz, count);
  else
    wholeFieldGather(tree, eos, hs, rho, a, gx, gy, gz, count);
  return inOriginalOrder(tree, std::move(h), rho, count, gx, gy, gz);
}

}  // namespace sphx
