// One sweep spread over ranks (sphx/sweep_shared.hpp).
#include "sphx/sweep_shared.hpp"

#include <omp.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "sweep_internal.hpp"
#include "vector_math.hpp"

namespace sphx {

ParticleId ShareLayout::firstId(int r) const noexcept {
  return static_cast<ParticleId>(std::min(n, firstChunk(r) * chunkSize));
}

ShareLayout ShareLayout::of(std::size_t n, int ranks) {
  if (n < 3) throw std::invalid_argument("an h sweep needs at least 3 particles");
  ShareLayout l;
  l.n = n;
  l.chunkSize = (n + kShareChunks - 1) / kShareChunks;
  l.chunks = (n + l.chunkSize - 1) / l.chunkSize;
  if (ranks < 1 || static_cast<std::size_t>(ranks) > l.chunks)
    throw std::invalid_argument("a sweep of " + std::to_string(n) + " particles is shared in " +
                                std::to_string(l.chunks) + " chunks: it runs on at most " + std::to_string(l.chunks) +
                                " ranks, not " + std::to_string(ranks));
  l.ranks = ranks;
  l.owner.resize(l.chunks);
  for (int r = 0; r < ranks; ++r)
    for (std::size_t c = l.firstChunk(r); c < l.firstChunk(r + 1); ++c) l.owner[c] = r;
  return l;
}

namespace {

using detail::CellTerms;

// This rank's part: its particles' and the probes' table rows, and per owned chunk each probe's neighbours
// of that chunk, nearest first (a SweepGeometry per chunk, its rows relative to the rank's first particle).
struct Share {
  ShareLayout layout;
  int rank = 0;
  std::size_t c0 = 0, c1 = 0;   // owned chunks
  ParticleId lo = 0, hi = 0;    // owned particles
  IdList rows;                  // the particle of each table row: lo … hi − 1, then the probes outside
  std::vector<ParticleId> probeRow;
  std::vector<SweepGeometry> chunkGeometry;
  std::vector<std::vector<std::uint32_t>> counts;  // the whole sample's N_n per probe and grid value
  std::vector<HInterval> windows;

  std::size_t owned(int r) const { return layout.firstChunk(r + 1) - layout.firstChunk(r); }
  bool mine(ParticleId j) const { return j >= lo && j < hi; }
};

Share planShare(const ParticleSet& particles, const IdList& probes, int rank, int ranks) {
  Share s;
  s.layout = ShareLayout::of(particles.size(), ranks);
  s.rank = rank;
  s.c0 = s.layout.firstChunk(rank);
  s.c1 = s.layout.firstChunk(rank + 1);
  s.lo = s.layout.firstId(rank);
  s.hi = s.layout.firstId(rank + 1);
  for (ParticleId i = s.lo; i < s.hi; ++i) s.rows.push_back(i);
  std::unordered_map<ParticleId, ParticleId> extra;
  for (const ParticleId id : probes) {
    if (id >= particles.size()) throw std::invalid_argument("probe id " + std::to_string(id) + " is out of range");
    if (s.mine(id)) {
      s.probeRow.push_back(id - s.lo);
      continue;
    }
    const auto [it, added] = extra.try_emplace(id, static_cast<ParticleId>(s.rows.size()));
    if (added) s.rows.push_back(id);
    s.probeRow.push_back(it->second);
  }
  return s;
}

// Each probe's whole neighbourhood, once: its N_n and window interval, and its own chunks' neighbours.
void buildChunkGeometry(Share& s, const ParticleSet& particles, const IdList& probes, const HGrid& grid,
                        KernelKind kernel, const NeighbourWindow& window, const WorkControl& control) {
  const std::size_t owned = s.c1 - s.c0;
  s.chunkGeometry.assign(owned, SweepGeometry{});
  for (SweepGeometry& g : s.chunkGeometry) {
    g.grid = grid;
    g.kernel = kernel;
    g.base = s.lo;
    g.probes.resize(probes.size());
  }
  s.counts.resize(probes.size());
  s.windows.resize(probes.size());
  CancelPoll poll(control, "neighbourhoods", probes.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t p = 0; p < probes.size(); ++p) {
    poll.run([&] {
      const SweepGeometry whole = buildSweepGeometry(particles, IdList{probes[p]}, grid, kernel);
      const ProbeNeighbourhood& nb = whole.probes[0];
      s.counts[p] = nb.inside;
      s.windows[p] = windowInterval(whole, 0, particles.size(), window);
      for (SweepGeometry& g : s.chunkGeometry) {
        g.probes[p].id = probes[p];
        g.probes[p].row = s.probeRow[p];
      }
      for (std::size_t q = 0; q < nb.j.size(); ++q) {
        const ParticleId j = nb.j[q];
        if (!s.mine(j)) continue;
        ProbeNeighbourhood& out = s.chunkGeometry[s.layout.chunkOf(j) - s.c0].probes[p];
        out.j.push_back(j - s.lo);
        out.d2.push_back(nb.d2[q]);
        out.r.push_back(nb.r[q]);
        out.mux.push_back(nb.mux[q]);
        out.muy.push_back(nb.muy[q]);
        out.muz.push_back(nb.muz[q]);
        out.lnR.push_back(nb.lnR[q]);
      }
    });
  }
  poll.finish();
  for (SweepGeometry& g : s.chunkGeometry) g = recountSweepGeometry(std::move(g), grid, kernel);
}

// Per-chunk values of `items` items (perChunk doubles each chunk) from every rank, added in chunk order:
// `mine` holds this rank's owned chunks item after item; the sums go to add(item, chunk values).
template <class Add>
void gatherChunks(Collective& comm, const Share& s, const std::vector<double>& mine, std::size_t items,
                  std::size_t perChunk, std::vector<double>& all, Add&& add) {
  comm.allgather(mine, all);
  std::vector<std::size_t> offset(static_cast<std::size_t>(s.layout.ranks) + 1, 0);
  for (int r = 0; r < s.layout.ranks; ++r)
    offset[static_cast<std::size_t>(r) + 1] = offset[static_cast<std::size_t>(r)] + items * s.owned(r) * perChunk;
  if (all.size() != offset.back()) throw std::logic_error("the ranks' partial sums do not match");
  for (std::size_t i = 0; i < items; ++i)
    for (std::size_t c = 0; c < s.layout.chunks; ++c) {
      const int r = s.layout.owner[c];
      const std::size_t local = c - s.layout.firstChunk(r);
      add(i, &all[offset[static_cast<std::size_t>(r)] + (i * s.owned(r) + local) * perChunk]);
    }
}

class SharedSums final : public detail::CurveSums {
 public:
  SharedSums(const Share& s, std::vector<SweepContext> contexts, Collective& comm, double totalMass)
      : m_s(s), m_ctx(std::move(contexts)), m_comm(comm), m_totalMass(totalMass),
        m_powR(static_cast<std::size_t>(omp_get_max_threads())) {}

  void fields(const std::vector<std::size_t>& probes, std::size_t k0, std::size_t width, Vec3* out,
              CancelPoll& poll) override {
    constexpr std::size_t kPer = 3 * kSweepBlock;
    const std::size_t owned = m_ctx.size();
    m_mine.assign(probes.size() * owned * kPer, 0.0);
#pragma omp parallel for schedule(dynamic, 1) collapse(2)
    for (std::size_t i = 0; i < probes.size(); ++i)
      for (std::size_t c = 0; c < owned; ++c)
        poll.capture([&] {
          Vec3 f[kSweepBlock];
          detail::fieldsOnGrid(m_ctx[c], probes[i], k0, 0, width, f);
          double* to = &m_mine[(i * owned + c) * kPer];
          for (std::size_t l = 0; l < width; ++l)
            for (int d = 0; d < 3; ++d) to[3 * l + static_cast<std::size_t>(d)] = f[l][d];
        });
    poll.check();
    std::fill(out, out + probes.size() * kSweepBlock, Vec3::Zero());
    gatherChunks(m_comm, m_s, m_mine, probes.size(), kPer, m_all, [&](std::size_t i, const double* v) {
      for (std::size_t l = 0; l < width; ++l) out[i * kSweepBlock + l] += Vec3(v[3 * l], v[3 * l + 1], v[3 * l + 2]);
    });
  }

  void tails(const std::vector<std::size_t>& probes, std::size_t k, const detail::TailShape& t, double* out,
             CancelPoll& poll) override {
    const std::size_t owned = m_ctx.size();
    m_mine.assign(probes.size() * owned, 0.0);
#pragma omp parallel for schedule(dynamic, 1) collapse(2)
    for (std::size_t i = 0; i < probes.size(); ++i)
      for (std::size_t c = 0; c < owned; ++c)
        poll.capture([&] {
          const ProbeNeighbourhood& nb = m_ctx[c].geometry.probes[probes[i]];
          std::vector<double>& powR = m_powR[static_cast<std::size_t>(omp_get_thread_num())];
          powR.resize(nb.lnR.size());
          detail::scaledExp(nb.lnR.data(), powR.data(), powR.size(), 2.0 - 3.0 * m_ctx[c].eos.gamma, 1.0);
          m_mine[i * owned + c] = detail::tailBoundAt(m_ctx[c], probes[i], k, t, powR.data(), m_totalMass);
        });
    poll.check();
    std::fill(out, out + probes.size(), 0.0);
    gatherChunks(m_comm, m_s, m_mine, probes.size(), 1, m_all, [&](std::size_t i, const double* v) { out[i] += *v; });
  }

  std::uint32_t count(std::size_t p, std::size_t k) const override { return m_s.counts[p][k]; }
  HInterval window(std::size_t p, const NeighbourWindow&) const override { return m_s.windows[p]; }

 private:
  const Share& m_s;
  std::vector<SweepContext> m_ctx;  // one per owned chunk
  Collective& m_comm;
  double m_totalMass;
  std::vector<std::vector<double>> m_powR;
  std::vector<double> m_mine, m_all;
};

// A cell's terms in the probe's whole neighbourhood order, each neighbour's from the rank that owns it.
class SharedCells final : public detail::CellSource {
 public:
  SharedCells(const Share& s, Collective& comm) : m_s(s), m_comm(comm) {}
  void fill(const SweepContext& c, std::size_t p, std::size_t k, std::size_t count, CellTerms& out) const override {
    const ProbeNeighbourhood& nb = c.geometry.probes[p];  // the whole neighbourhood, particle ids
    const SweepTableLayout& layout = c.pressure.layout;
    const double* a = c.pressure.a.data();
    const double* s = c.density.slope.data();
    const auto terms = [&](std::size_t row, double* to) {
      const std::size_t i0 = layout.index(k, row), i1 = layout.index(k + 1, row);
      to[0] = a[i0];
      to[1] = a[i0] * s[i0];
      to[2] = a[i1];
      to[3] = a[i1] * s[i1];
    };
    out.k = k;
    terms(nb.row, out.self);
    std::vector<double> mine, all;
    std::vector<std::size_t> from(static_cast<std::size_t>(m_s.layout.ranks) + 1, 0);
    for (std::size_t q = 0; q < count; ++q) {
      const ParticleId j = nb.j[q];
      ++from[static_cast<std::size_t>(m_s.layout.owner[m_s.layout.chunkOf(j)]) + 1];
      if (!m_s.mine(j)) continue;
      double t[4];
      terms(j - m_s.lo, t);
      mine.insert(mine.end(), t, t + 4);
    }
    m_comm.allgather(mine, all);
    for (std::size_t r = 1; r < from.size(); ++r) from[r] += from[r - 1];
    if (all.size() != 4 * from.back()) throw std::logic_error("the ranks' cell terms do not match");
    for (auto* v : {&out.a0, &out.as0, &out.a1, &out.as1}) v->resize(count);
    for (std::size_t q = 0; q < count; ++q) {
      const double* t = &all[4 * from[static_cast<std::size_t>(m_s.layout.owner[m_s.layout.chunkOf(nb.j[q])])]++];
      out.a0[q] = t[0];
      out.as0[q] = t[1];
      out.a1[q] = t[2];
      out.as1[q] = t[3];
    }
  }

 private:
  const Share& m_s;
  Collective& m_comm;
};

}  // namespace

SharedSweep sharedSweep(const ParticleSet& particles, const IdList& probes, const HGrid& grid, KernelKind kernel,
                        const Polytrope& eos, const std::vector<Vec3>& exact, const OptimumOptions& options,
                        Collective& comm, const WorkControl& control) {
  if (probes.empty()) throw std::invalid_argument("an h sweep needs at least one probe");
  Share s = planShare(particles, probes, comm.rank(), comm.size());
  const DensityTable density = buildDensityTable(particles, grid, kernel, control, &s.rows);
  const PressureTable pressure = buildPressureTable(density, eos, control);
  buildChunkGeometry(s, particles, probes, grid, kernel, options.window, control);

  SharedSweep out;
  {
    std::vector<SweepContext> contexts;
    for (const SweepGeometry& g : s.chunkGeometry) contexts.push_back(SweepContext{particles, g, density, pressure, eos});
    // Every rank owns a chunk at least (ShareLayout::of); the first gives the grid, the kernel and the probes.
    const SweepContext first{particles, s.chunkGeometry.at(0), density, pressure, eos};
    SharedSums sums(s, std::move(contexts), comm, particles.masses().sum());
    out.curves = detail::computeCurvesWith(first, exact, options.window, control, sums);
  }
  // The optima probe after probe, every rank in step: the searches ask for the same cells in the same order.
  const SharedCells cells(s, comm);
  out.optima.resize(probes.size());
  for (std::size_t p = 0; p < probes.size(); ++p) {
    SweepGeometry whole = buildSweepGeometry(particles, IdList{probes[p]}, grid, kernel);
    whole.probes[0].row = s.probeRow[p];
    const SweepContext c{particles, whole, density, pressure, eos, &cells};
    out.optima[p] = std::move(findOptima(c, {out.curves[p]}, options)[0]);
    control.report("optima", static_cast<double>(p + 1) / static_cast<double>(probes.size()));
  }
  return out;
}

}  // namespace sphx
