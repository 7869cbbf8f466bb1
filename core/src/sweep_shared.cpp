// One sweep spread over ranks (sphx/sweep_shared.hpp).
#include "sphx/sweep_shared.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <chrono>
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

// Per owned chunk, each probe's neighbours among that chunk's particles, nearest first (the same lists on
// any number of ranks); the whole sample's N_n from every rank's counts, and each probe's window interval
// from the order statistics of its distances to every particle.
void buildChunkGeometry(Share& s, const ParticleSet& particles, const IdList& probes, const HGrid& grid,
                        KernelKind kernel, const NeighbourWindow& window, Collective& comm, const WorkControl& control) {
  const std::size_t owned = s.c1 - s.c0;
  const double zeta = kernelConstants(kernel).support;
  const std::size_t n = particles.size();
  s.chunkGeometry.assign(owned, SweepGeometry{});
  for (SweepGeometry& g : s.chunkGeometry) {
    g.grid = grid;
    g.kernel = kernel;
    g.base = s.lo;
    g.probes.resize(probes.size());
  }
  s.windows.assign(probes.size(), HInterval{0.0, std::numeric_limits<double>::infinity()});
  CancelPoll poll(control, "neighbourhoods", probes.size() * owned);
#pragma omp parallel
  {
    std::vector<double> d2;
#pragma omp for schedule(dynamic, 1) collapse(2)
    for (std::size_t p = 0; p < probes.size(); ++p)
      for (std::size_t c = 0; c < owned; ++c)
        poll.run([&] {
          const auto from = static_cast<ParticleId>((s.c0 + c) * s.layout.chunkSize);
          const auto to = static_cast<ParticleId>(std::min(n, (s.c0 + c + 1) * s.layout.chunkSize));
          ProbeNeighbourhood& nb = s.chunkGeometry[c].probes[p];
          detail::sortedNeighbourhood(particles, probes[p], from, to, grid, zeta, true, d2, nb);
          for (ParticleId& j : nb.j) j -= s.lo;  // table rows
          nb.row = s.probeRow[p];
        });
#pragma omp for schedule(dynamic, 1)
    for (std::size_t p = 0; p < probes.size(); ++p)
      poll.capture([&] {
        if (window.whole()) return;
        detail::distancesInRange(particles.positions(), probes[p], 0, static_cast<ParticleId>(n), d2);
        s.windows[p] = detail::windowIntervalOf(d2.size(), n, zeta, window, [&](std::size_t q) {
          std::nth_element(d2.begin(), d2.begin() + static_cast<std::ptrdiff_t>(q), d2.end());
          return std::sqrt(d2[q]);
        });
      });
  }
  poll.finish();
  // N_n per probe and grid value: this rank's counts, then every rank's added (integers, exact as doubles).
  const std::size_t total = grid.size();
  std::vector<double> mine(probes.size() * total, 0.0), all;
  for (const SweepGeometry& g : s.chunkGeometry)
    for (std::size_t p = 0; p < probes.size(); ++p)
      for (std::size_t k = 0; k < total; ++k) mine[p * total + k] += g.probes[p].inside[k];
  comm.allgather(mine, all, std::vector<std::size_t>(static_cast<std::size_t>(s.layout.ranks), mine.size()));
  s.counts.assign(probes.size(), std::vector<std::uint32_t>(total, 0));
  for (std::size_t r = 0; r < all.size() / mine.size(); ++r)
    for (std::size_t p = 0; p < probes.size(); ++p)
      for (std::size_t k = 0; k < total; ++k)
        s.counts[p][k] += static_cast<std::uint32_t>(all[(r * probes.size() + p) * total + k]);
}

// Per-chunk values of `items` items (perChunk doubles each chunk) from every rank, added in chunk order:
// `mine` holds this rank's owned chunks item after item; the sums go to add(item, chunk values).
template <class Add>
void gatherChunks(Collective& comm, const Share& s, const std::vector<double>& mine, std::size_t items,
                  std::size_t perChunk, std::vector<double>& all, Add&& add) {
  std::vector<std::size_t> counts(static_cast<std::size_t>(s.layout.ranks));
  std::vector<std::size_t> offset(counts.size() + 1, 0);
  for (std::size_t r = 0; r < counts.size(); ++r) {
    counts[r] = items * s.owned(static_cast<int>(r)) * perChunk;
    offset[r + 1] = offset[r] + counts[r];
  }
  comm.allgather(mine, all, counts);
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

  // The three steps of a block, each a collective over all the probes (every rank calls it alike).
  void block(const std::vector<std::size_t>& probes, std::size_t k0, std::size_t width, const detail::TailShape& t,
             const Record& record, const Settle& settle, CancelPoll& poll) override {
    std::vector<Vec3> f(probes.size() * kSweepBlock), along(probes.size());
    fields(probes, k0, width, f.data(), poll);  // each step checks the poll before its exchange
    std::vector<char> due(probes.size(), 0);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < probes.size(); ++i) due[i] = record(i, &f[i * kSweepBlock], along[i]) ? 1 : 0;
    std::vector<std::size_t> checking, index;
    std::vector<Vec3> axes;
    for (std::size_t i = 0; i < probes.size(); ++i)
      if (due[i] != 0) {
        checking.push_back(probes[i]);
        index.push_back(i);
        axes.push_back(along[i]);
      }
    if (checking.empty()) return;
    std::vector<double> bound(checking.size());
    tails(checking, k0 + width - 1, t, axes.data(), bound.data(), poll);
    for (std::size_t i = 0; i < checking.size(); ++i) settle(index[i], bound[i]);
  }

  std::uint32_t count(std::size_t p, std::size_t k) const override { return m_s.counts[p][k]; }
  HInterval window(std::size_t p, const NeighbourWindow&) const override { return m_s.windows[p]; }

 private:
  // The fields of `probes` at the grid values k0 … k0 + width − 1: out[i·kSweepBlock + l].
  void fields(const std::vector<std::size_t>& probes, std::size_t k0, std::size_t width, Vec3* out,
              CancelPoll& poll) {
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

  // The tail bound U(h_k) of each of `probes`, its first axis along[i]: out[i].
  void tails(const std::vector<std::size_t>& probes, std::size_t k, const detail::TailShape& t, const Vec3* along,
             double* out, CancelPoll& poll) {
    const std::size_t owned = m_ctx.size();
    constexpr std::size_t kPer = std::size(detail::TailSums{}.s);
    m_mine.assign(probes.size() * owned * kPer, 0.0);
#pragma omp parallel for schedule(dynamic, 1) collapse(2)
    for (std::size_t i = 0; i < probes.size(); ++i)
      for (std::size_t c = 0; c < owned; ++c)
        poll.capture([&] {
          const ProbeNeighbourhood& nb = m_ctx[c].geometry.probes[probes[i]];
          std::vector<double>& powR = m_powR[static_cast<std::size_t>(omp_get_thread_num())];
          powR.resize(nb.lnR.size());
          detail::scaledExp(nb.lnR.data(), powR.data(), powR.size(), 2.0 - 3.0 * m_ctx[c].eos.gamma, 1.0);
          const detail::TailSums s = detail::tailSumsAt(m_ctx[c], probes[i], k, t, powR.data(), m_totalMass, along[i]);
          std::copy(std::begin(s.s), std::end(s.s), m_mine.begin() + static_cast<std::ptrdiff_t>((i * owned + c) * kPer));
        });
    poll.check();
    // Each chunk's sums, added in chunk order (the same on every rank), then U.
    std::vector<detail::TailSums> whole(probes.size());
    gatherChunks(m_comm, m_s, m_mine, probes.size(), kPer, m_all, [&](std::size_t i, const double* v) {
      for (std::size_t a = 0; a < kPer; ++a) whole[i].s[a] += v[a];
    });
    for (std::size_t i = 0; i < probes.size(); ++i) out[i] = detail::tailBound(whole[i]);
  }

  const Share& m_s;
  std::vector<SweepContext> m_ctx;  // one per owned chunk
  Collective& m_comm;
  double m_totalMass;
  std::vector<std::vector<double>> m_powR;
  std::vector<double> m_mine, m_all;
};

// The field of one probe between grid values: each owned chunk's sum in its cell (ProbeFieldAt on the
// chunk's neighbours), exchanged, and the chunks' sums added in chunk order.
class SharedField final : public detail::CellSource {
 public:
  SharedField(const Share& s, const std::vector<SweepContext>& chunks, std::size_t p, Collective& comm)
      : m_s(s), m_comm(comm), m_cells(chunks.size()) {
    for (std::size_t c = 0; c < chunks.size(); ++c) m_at.emplace_back(chunks[c], p, m_cells[c].terms);
  }
  Vec3 fieldAt(double h) override {
    m_mine.resize(3 * m_at.size());
    for (std::size_t c = 0; c < m_at.size(); ++c) {
      const Vec3 f = m_at[c](h);
      for (int d = 0; d < 3; ++d) m_mine[3 * c + static_cast<std::size_t>(d)] = f[d];
    }
    Vec3 sum = Vec3::Zero();
    gatherChunks(m_comm, m_s, m_mine, 1, 3, m_all, [&](std::size_t, const double* v) { sum += Vec3(v[0], v[1], v[2]); });
    return sum;
  }

 private:
  struct Cells {
    CellTerms terms[2];
  };
  const Share& m_s;
  Collective& m_comm;
  std::vector<Cells> m_cells;  // each chunk's last two cells (ProbeFieldAt's storage)
  std::vector<detail::ProbeFieldAt> m_at;
  std::vector<double> m_mine, m_all;
};

}  // namespace

SharedSweep sharedSweep(const ParticleSet& particles, const IdList& probes, const HGrid& grid, KernelKind kernel,
                        const Polytrope& eos, const std::vector<Vec3>& exact, const OptimumOptions& options,
                        Collective& comm, const WorkControl& progress) {
  if (probes.empty()) throw std::invalid_argument("an h sweep needs at least one probe");
  const WorkControl control{{}, progress.progress};  // progress only: no rank may cancel alone
  using Clock = std::chrono::steady_clock;
  const auto since = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };
  SharedSweep out;
  Share s = planShare(particles, probes, comm.rank(), comm.size());
  auto t = Clock::now();
  const DensityTable density = buildDensityTable(particles, grid, kernel, control, &s.rows);
  const PressureTable pressure = buildPressureTable(density, eos, control);
  std::vector<double> none;
  comm.allgather({}, none, std::vector<std::size_t>(static_cast<std::size_t>(comm.size()), 0));  // a barrier: a
  // stage's time on every rank includes waiting for its slowest
  out.densitySeconds = since(t);
  t = Clock::now();
  buildChunkGeometry(s, particles, probes, grid, kernel, options.window, comm, control);  // ends in a collective
  out.neighbourSeconds = since(t);
  out.rows = s.rows.size();
  for (const SweepGeometry& g : s.chunkGeometry)
    for (const ProbeNeighbourhood& nb : g.probes) out.entries += nb.j.size();
  t = Clock::now();
  {
    std::vector<SweepContext> contexts;
    for (const SweepGeometry& g : s.chunkGeometry) contexts.push_back(SweepContext{particles, g, density, pressure, eos});
    // Every rank owns a chunk at least (ShareLayout::of); the first gives the grid, the kernel and the probes.
    const SweepContext first{particles, s.chunkGeometry.at(0), density, pressure, eos};
    SharedSums sums(s, std::move(contexts), comm, particles.masses().sum());
    out.curves = detail::computeCurvesWith(first, exact, options.window, control, sums);
  }
  out.curveSeconds = since(t);
  t = Clock::now();
  // The optima probe after probe, every rank in step: each search asks for the same fields in the same
  // order, each summed by the chunks' owners. The search itself reads the probe's distances to every
  // particle (N_n at any h, the events of sparse cells, the window): sorted here, d² and r only.
  std::vector<SweepContext> chunks;
  for (const SweepGeometry& g : s.chunkGeometry) chunks.push_back(SweepContext{particles, g, density, pressure, eos});
  out.optima.resize(probes.size());
  std::vector<double> d2;
  for (std::size_t p = 0; p < probes.size(); ++p) {
    SweepGeometry whole;
    whole.grid = grid;
    whole.kernel = kernel;
    whole.probes.resize(1);
    detail::sortedNeighbourhood(particles, probes[p], 0, static_cast<ParticleId>(particles.size()), grid,
                                kernelConstants(kernel).support, false, d2, whole.probes[0]);
    // Its ids are particles, not rows of this rank's tables: nothing may read the tables through it (every
    // field goes through `field`), and a row past the tables makes a mistake fail loudly.
    whole.probes[0].row = std::numeric_limits<ParticleId>::max();
    SharedField field(s, chunks, p, comm);
    const SweepContext c{particles, whole, density, pressure, eos, &field};
    out.optima[p] = std::move(findOptima(c, {out.curves[p]}, options)[0]);
    control.report("optima", static_cast<double>(p + 1) / static_cast<double>(probes.size()));
  }
  out.optimaSeconds = since(t);
  return out;
}

}  // namespace sphx
