// The whole-field engine's passes (sphx/field_engine.hpp): the pair lists' use, the gather and the
// symmetric forms of eqs. (3) and (4), and the way back to the original order. The tree is in
// bucket_tree.cpp, h per particle in field_smoothing.cpp.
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
#include "vector_math.hpp"

namespace sphx {

using cluster::kI;
using cluster::kJ;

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
    // In blocks, so that P/ρ² = K ρ^(γ−2) = K exp((γ − 2) ln ρ) goes through the vector exp and log.
    constexpr std::size_t kBlock = 256;
#pragma omp for schedule(static)
    for (std::size_t b = 0; b < n; b += kBlock) {
      const std::size_t e = std::min(n, b + kBlock);
      for (std::size_t s = b; s < e; ++s) {
        double r = arrays.m[s] * kc.f0, cnt = 0.0;  // the self term m f(0) (× 1 for eq. (2): exact)
        for (std::size_t p = 0; p < kParts; ++p) {
          r += part(p, 0)[s];
          cnt += part(p, 1)[s];
        }
        rho[s] = r * invPi * ih * ih * ih;  // eq. (4)
        count[s] = static_cast<std::uint32_t>(cnt);
      }
      if (eos.gamma == 2.0) {  // ρ⁰ = 1 as pow has it for every ρ (exp(0 · ln 0) would be NaN)
        std::fill(a.begin() + static_cast<std::ptrdiff_t>(b), a.begin() + static_cast<std::ptrdiff_t>(e), eos.K);
      } else {
        double lnRho[kBlock];
        detail::logOf(rho.data() + b, lnRho, e - b);
        detail::scaledExp(lnRho, a.data() + b, e - b, eos.gamma - 2.0, eos.K);
      }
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
