// The h grid and each probe's sorted neighbourhood.
#include <algorithm>
#include <limits>
#include <bit>
#include <cstdint>
#include <functional>
#include <utility>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "radix_sort.hpp"
#include "sweep_internal.hpp"
#include "sphx/smoothing.hpp"
#include "sphx/sweep.hpp"
#include "vector_math.hpp"

namespace sphx {

HGrid::HGrid(double h0, int perOctave, std::size_t mainSize, std::size_t totalSize)
    : m_h0(h0), m_perOctave(perOctave), m_mainSize(mainSize), m_totalSize(totalSize) {
  if (!(h0 > 0.0) || perOctave < 1 || mainSize < 2 || totalSize < mainSize)
    throw std::invalid_argument("HGrid: invalid grid");
  const std::size_t count = totalSize + static_cast<std::size_t>(perOctave);
  m_bound.resize(count);
  for (std::size_t b = 0; b < count; ++b) {
    // The first octave from exp2, every later one by exact doubling: h_{b+m} = 2 h_b.
    m_bound[b] = b < static_cast<std::size_t>(perOctave)
                     ? h0 * std::exp2(static_cast<double>(b) / perOctave)
                     : 2.0 * m_bound[b - static_cast<std::size_t>(perOctave)];
  }
  m_bound2.resize(count);
  for (std::size_t b = 0; b < count; ++b) m_bound2[b] = m_bound[b] * m_bound[b];
}

std::size_t HGrid::cellOf(double h) const noexcept {
  if (!(h >= m_bound[0]) || !(h < m_bound[m_totalSize - 1])) return npos;
  auto k = static_cast<std::size_t>(std::floor(m_perOctave * std::log2(h / m_h0)));
  k = std::min(k, m_totalSize - 2);
  while (k + 1 < m_totalSize - 1 && h >= m_bound[k + 1]) ++k;
  while (k > 0 && h < m_bound[k]) --k;
  return k;
}

namespace {

void checkSweepInput(std::size_t n, const IdList& probes, std::size_t hValues) {
  if (n < 3) throw std::invalid_argument("an h sweep needs at least 3 particles");
  if (hValues < 2) throw std::invalid_argument("an h sweep needs at least 2 values of h");
  if (probes.empty()) throw std::invalid_argument("an h sweep needs at least one probe");
  for (const ParticleId id : probes)
    if (id >= n) throw std::invalid_argument("probe id " + std::to_string(id) + " is out of range");
}

// |x_i − x_j|² for every j ≠ i, in particle order.
void distancesToOthers(const PositionsView& x, ParticleId i, std::vector<double>& d2) {
  detail::distancesInRange(x, i, 0, static_cast<ParticleId>(x.cols()), d2);
}

// inside[k] = the neighbours with d² < (ζh_k)², the test sweepNeighbours and the field's lanes make.
// For M4 (ζ = 2) ζh_k is the grid boundary h_{k+m} bit for bit.
void countInside(ProbeNeighbourhood& nb, const HGrid& grid, double zeta) {
  const std::size_t total = grid.size(), keep = nb.d2.size();
  nb.inside.resize(total);
  for (std::size_t k = 0, q = 0; k < total; ++k) {
    const double s = zeta * grid.h(k), s2 = s * s;
    while (q < keep && nb.d2[q] < s2) ++q;
    nb.inside[k] = static_cast<std::uint32_t>(q);
  }
}

}  // namespace

HGrid planSweepGrid(const ParticleSet& particles, const IdList& probes, std::size_t hValues, KernelKind kernel,
                    const WorkControl& control) {
  const std::size_t n = particles.size();
  checkSweepInput(n, probes, hValues);
  CancelPoll poll(control, "planning the h grid", probes.size());
  // Per probe, from its distances to the others: just below the first (non-coincident) neighbour's
  // entry into the support ζh (no neighbour there, E_r = 1); the h for 50 % of N; and every other particle
  // inside ζh, and four doublings more (where |e| is small, far out, the tail bound holds only once |a| has fallen well
  // below it). Order statistics, so O(N) per probe and no neighbourhood is kept.
  const double zeta = kernelConstants(kernel).support;
  std::vector<double> hLow(probes.size()), hHalf(probes.size()), hAll(probes.size());
  const std::size_t count = std::clamp<std::size_t>(n / 2, 1, n - 2);  // as hForCount's clamp to N − 1 others
#pragma omp parallel
  {
    std::vector<double> d2;
#pragma omp for schedule(dynamic, 1)
    for (std::size_t p = 0; p < probes.size(); ++p) {
      poll.run([&] {
        d2.reserve(n - 1);
        distancesToOthers(particles.positions(), probes[p], d2);
        double nearest = std::numeric_limits<double>::infinity(), farthest = 0.0;
        for (const double v : d2) {
          if (v > 0.0 && v < nearest) nearest = v;
          farthest = std::max(farthest, v);
        }
        hLow[p] = nearest < std::numeric_limits<double>::infinity() ? (0.99 / zeta) * std::sqrt(nearest) : 0.0;
        const auto kth = d2.begin() + static_cast<std::ptrdiff_t>(count - 1);
        std::nth_element(d2.begin(), kth, d2.end());
        const double below = *kth, above = *std::min_element(kth + 1, d2.end());
        hHalf[p] = hForNeighbourCount(std::sqrt(below), std::sqrt(above), zeta);
        hAll[p] = (16.0 / zeta) * std::sqrt(farthest);
      });
    }
  }
  poll.finish();
  const double h0 = *std::min_element(hLow.begin(), hLow.end());
  const double hHi = std::max(*std::max_element(hHalf.begin(), hHalf.end()), h0 * 1.0001);
  const double hTop = std::max(*std::max_element(hAll.begin(), hAll.end()), hHi);
  if (!(h0 > 0.0)) throw std::invalid_argument("an h sweep needs particles that do not all coincide");
  // m values per doubling, so that hValues values span [h0, hHi].
  const int m = std::max(1, static_cast<int>(std::lround(static_cast<double>(hValues - 1) / std::log2(hHi / h0))));
  const auto total = std::max(hValues, static_cast<std::size_t>(std::ceil(m * std::log2(hTop / h0))) + 2);
  return HGrid(h0, m, hValues, total);
}

SweepGeometry buildSweepGeometry(const ParticleSet& particles, const IdList& probes, const HGrid& grid,
                                 KernelKind kernel, const WorkControl& control) {
  const std::size_t n = particles.size();
  checkSweepInput(n, probes, grid.mainSize());
  CancelPoll poll(control, "neighbourhoods", probes.size());
  const double zeta = kernelConstants(kernel).support;

  // Every probe's distances to every other particle, sorted.
  SweepGeometry g;
  g.grid = grid;
  g.kernel = kernel;
  g.probes.resize(probes.size());
#pragma omp parallel
  {
    std::vector<double> d2;
#pragma omp for schedule(dynamic, 1)
    for (std::size_t p = 0; p < probes.size(); ++p) {
      poll.run([&] {
        detail::sortedNeighbourhood(particles, probes[p], 0, static_cast<ParticleId>(n), grid, zeta, true, d2,
                                    g.probes[p]);
      });
    }
  }
  poll.finish();
  return g;
}

SweepGeometry buildSweepGeometry(const ParticleSet& particles, const IdList& probes, std::size_t hValues,
                                 KernelKind kernel, const WorkControl& control) {
  return buildSweepGeometry(particles, probes, planSweepGrid(particles, probes, hValues, kernel, control), kernel,
                            control);
}

SweepGeometry recountSweepGeometry(SweepGeometry geometry, const HGrid& grid, KernelKind kernel) {
  geometry.grid = grid;
  geometry.kernel = kernel;
  const double zeta = kernelConstants(kernel).support;
#pragma omp parallel for schedule(static)
  for (std::size_t p = 0; p < geometry.probes.size(); ++p) countInside(geometry.probes[p], grid, zeta);
  return geometry;
}

HInterval windowInterval(const SweepGeometry& g, std::size_t p, std::size_t n, const NeighbourWindow& w) {
  const ProbeNeighbourhood& nb = g.probes[p];
  return detail::windowIntervalOf(nb.r.size(), n, kernelConstants(g.kernel).support, w,
                                  [&](std::size_t q) { return nb.r[q]; });
}

namespace detail {

void distancesInRange(const PositionsView& x, ParticleId i, ParticleId from, ParticleId to, std::vector<double>& d2) {
  const Vec3 xi = x.col(i);
  d2.clear();
  for (ParticleId j = from; j < to; ++j) {
    if (j == i) continue;
    const auto c = static_cast<Eigen::Index>(j);
    const double dx = xi.x() - x(0, c), dy = xi.y() - x(1, c), dz = xi.z() - x(2, c);
    d2.push_back(dx * dx + dy * dy + dz * dz);
  }
}

void sortedNeighbourhood(const ParticleSet& particles, ParticleId i, ParticleId from, ParticleId to, const HGrid& grid,
                         double zeta, bool full, std::vector<double>& d2, ProbeNeighbourhood& nb) {
  const PositionsView x = particles.positions();
  nb.id = nb.row = i;
  distancesInRange(x, i, from, to, d2);
  std::vector<std::uint64_t> key;
  std::vector<ParticleId> id;
  key.reserve(d2.size());
  id.reserve(d2.size());
  for (std::size_t q = 0; q < d2.size(); ++q) {
    // the order a kd-tree uses, so N_n agrees bit for bit
    key.push_back(std::bit_cast<std::uint64_t>(d2[q]));
    const auto j = static_cast<ParticleId>(from + q);
    id.push_back(j < i ? j : j + (i >= from && i < to ? 1 : 0));
  }
  sortByKey(key, id);  // by d², then by id
  const std::size_t keep = key.size();
  nb.j = std::move(id);
  nb.d2.resize(keep);
  nb.r.resize(keep);
  for (std::size_t q = 0; q < keep; ++q) {
    nb.d2[q] = std::bit_cast<double>(key[q]);
    nb.r[q] = std::sqrt(nb.d2[q]);
  }
  countInside(nb, grid, zeta);
  if (!full) return;
  nb.mux.resize(keep);
  nb.muy.resize(keep);
  nb.muz.resize(keep);
  nb.lnR.resize(keep);
  logOf(nb.r.data(), nb.lnR.data(), keep);
  const Vec3 xi = x.col(i);
  for (std::size_t q = 0; q < keep; ++q) {
    const Vec3 mu = nb.r[q] > 0.0 ? Vec3((particles.masses()[nb.j[q]] / nb.r[q]) * (xi - x.col(nb.j[q]))) : Vec3::Zero();
    nb.mux[q] = mu.x();
    nb.muy[q] = mu.y();
    nb.muz[q] = mu.z();
  }
}

HInterval windowIntervalOf(std::size_t others, std::size_t n, double zeta, const NeighbourWindow& w,
                           const std::function<double(std::size_t)>& rAt) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  HInterval out{0.0, kInf};
  const double count = static_cast<double>(n);
  // N_n ≥ lo % of N from the entry of the ⌈lo·N/100⌉-th neighbour; N_n ≤ hi % until the next one after ⌊hi·N/100⌋.
  const auto nLo = static_cast<std::size_t>(std::ceil(w.lo * count / 100.0 - 1e-9));
  const auto nHi = static_cast<std::size_t>(std::floor(w.hi * count / 100.0 + 1e-9));
  // A margin of 1e-12 relative keeps the test d² < (ζh)² on the window's side of each end despite the
  // rounding of r = √d².
  if (nLo > 0) out.from = nLo <= others ? rAt(nLo - 1) / zeta * (1.0 + 1e-12) : kInf;
  if (nHi < others) out.to = rAt(nHi) / zeta * (1.0 - 1e-12);
  return out;
}

}  // namespace detail

}  // namespace sphx
