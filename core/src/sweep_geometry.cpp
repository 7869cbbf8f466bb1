// The h grid and each probe's sorted neighbourhood.
#include <algorithm>
#include <bit>
#include <cstdint>
#include <utility>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "radix_sort.hpp"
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

// h for `count` others from a probe's sorted distances to the others (count clamped to what exists).
double hForCount(const std::vector<double>& sortedR, std::size_t count) {
  count = std::clamp<std::size_t>(count, 1, sortedR.size() - 1);
  return hForNeighbourCount(sortedR[count - 1], sortedR[count]);
}

}  // namespace

SweepGeometry buildSweepGeometry(const ParticleSet& particles, const IdList& probes, std::size_t hValues,
                                 const CancelCheck& cancelled) {
  CancelPoll poll(cancelled);
  const std::size_t n = particles.size();
  if (n < 3) throw std::invalid_argument("an h sweep needs at least 3 particles");
  if (hValues < 2) throw std::invalid_argument("an h sweep needs at least 2 values of h");
  if (probes.empty()) throw std::invalid_argument("an h sweep needs at least one probe");
  for (const ParticleId id : probes)
    if (id >= n) throw std::invalid_argument("probe id " + std::to_string(id) + " is out of range");
  const Positions& x = particles.positions();

  // Every probe's distances to every other particle, sorted: the grid's ends come from them.
  SweepGeometry g;
  g.probes.resize(probes.size());
  std::vector<double> hLow(probes.size()), hHalf(probes.size()), hAll(probes.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t p = 0; p < probes.size(); ++p) {
    if (poll.stop()) continue;
    ProbeNeighbourhood& nb = g.probes[p];
    nb.id = probes[p];
    const Vec3 xi = x.col(nb.id);
    std::vector<std::uint64_t> key;
    std::vector<ParticleId> id;
    key.reserve(n - 1);
    id.reserve(n - 1);
    for (std::size_t j = 0; j < n; ++j) {
      if (j == nb.id) continue;
      const double dx = xi.x() - x(0, static_cast<Eigen::Index>(j));
      const double dy = xi.y() - x(1, static_cast<Eigen::Index>(j));
      const double dz = xi.z() - x(2, static_cast<Eigen::Index>(j));
      // the order a kd-tree uses, so N_n agrees bit for bit
      key.push_back(std::bit_cast<std::uint64_t>(dx * dx + dy * dy + dz * dz));
      id.push_back(static_cast<ParticleId>(j));
    }
    detail::sortByKey(key, id);  // by d², then by id
    nb.j = std::move(id);
    nb.d2.resize(key.size());
    nb.r.resize(key.size());
    for (std::size_t q = 0; q < key.size(); ++q) {
      nb.d2[q] = std::bit_cast<double>(key[q]);
      nb.r[q] = std::sqrt(nb.d2[q]);
    }
    // Just below the first (non-coincident) neighbour's entry: no neighbour there, E_r = 1.
    for (std::size_t q = 0; q < nb.r.size() && !(hLow[p] > 0.0); ++q) hLow[p] = 0.99 * 0.5 * nb.r[q];
    hHalf[p] = hForCount(nb.r, n / 2);
    // Every other particle inside 2h, and four doublings more: where |e| is small (far out) the tail bound
    // holds only once |a| has fallen well below it.
    hAll[p] = 16.0 * 0.5 * nb.r.back();
  }
  poll.finish();
  const double h0 = *std::min_element(hLow.begin(), hLow.end());
  const double hHi = std::max(*std::max_element(hHalf.begin(), hHalf.end()), h0 * 1.0001);
  const double hTop = std::max(*std::max_element(hAll.begin(), hAll.end()), hHi);
  if (!(h0 > 0.0)) throw std::invalid_argument("an h sweep needs particles that do not all coincide");
  // m values per doubling, so that hValues values span [h0, hHi].
  const int m = std::max(1, static_cast<int>(std::lround(static_cast<double>(hValues - 1) / std::log2(hHi / h0))));
  const auto total = std::max(hValues, static_cast<std::size_t>(std::ceil(m * std::log2(hTop / h0))) + 2);
  g.grid = HGrid(h0, m, hValues, total);

  const std::vector<double>& b2 = g.grid.bounds2();
  const double support2 = b2[total - 1 + static_cast<std::size_t>(m)];
  for (ProbeNeighbourhood& nb : g.probes) {
    const auto keep = static_cast<std::size_t>(std::lower_bound(nb.d2.begin(), nb.d2.end(), support2) - nb.d2.begin());
    nb.j.resize(keep);
    nb.d2.resize(keep);
    nb.r.resize(keep);
    nb.mux.resize(keep);
    nb.muy.resize(keep);
    nb.muz.resize(keep);
    nb.lnR.resize(keep);
    detail::logOf(nb.r.data(), nb.lnR.data(), keep);
    const Vec3 xi = x.col(nb.id);
    for (std::size_t q = 0; q < keep; ++q) {
      const Vec3 mu = nb.r[q] > 0.0 ? Vec3((particles.masses()[nb.j[q]] / nb.r[q]) * (xi - x.col(nb.j[q])))
                                    : Vec3::Zero();
      nb.mux[q] = mu.x();
      nb.muy[q] = mu.y();
      nb.muz[q] = mu.z();
    }
    nb.inside.resize(total);
    nb.core.resize(total);
    for (std::size_t k = 0, q = 0, c = 0; k < total; ++k) {
      const double s2 = b2[k + static_cast<std::size_t>(m)];  // (2 h_k)²
      while (q < keep && nb.d2[q] < s2) ++q;
      while (c < keep && nb.d2[c] < b2[k]) ++c;
      nb.inside[k] = static_cast<std::uint32_t>(q);
      nb.core[k] = static_cast<std::uint32_t>(c);
    }
  }
  return g;
}

HInterval windowInterval(const ProbeNeighbourhood& nb, std::size_t n, const NeighbourWindow& w) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  HInterval out{0.0, kInf};
  const double count = static_cast<double>(n);
  // N_n ≥ lo % of N from the entry of the ⌈lo·N/100⌉-th neighbour; N_n ≤ hi % until the next one after ⌊hi·N/100⌋.
  const auto nLo = static_cast<std::size_t>(std::ceil(w.lo * count / 100.0 - 1e-9));
  const auto nHi = static_cast<std::size_t>(std::floor(w.hi * count / 100.0 + 1e-9));
  // A margin of 1e-12 relative keeps the test d² < (2h)² on the window's side of each end despite the
  // rounding of r = √d².
  if (nLo > 0) out.from = nLo <= nb.r.size() ? 0.5 * nb.r[nLo - 1] * (1.0 + 1e-12) : kInf;
  if (nHi < nb.r.size()) out.to = 0.5 * nb.r[nHi] * (1.0 - 1e-12);
  return out;
}

}  // namespace sphx
