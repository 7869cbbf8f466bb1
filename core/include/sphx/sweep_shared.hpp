#pragma once
// One sweep of one sample spread over ranks (README "One large sample across ranks"). Each rank owns a
// share of the particles: it computes their rows of the density table and their terms of every probe's
// field at every grid value, and the ranks exchange partial sums. The particles are cut into chunks of
// consecutive ids that do not depend on the number of ranks; every sum is taken chunk by chunk (each
// chunk's neighbours nearest first) and the chunks' sums added in chunk order, so any number of ranks gives
// the same bits. The core knows no MPI: the caller passes its collective (the CLI's is MPI's).
#include <cstddef>
#include <vector>

#include "sphx/sweep.hpp"

namespace sphx {

// The ranks' one collective operation.
class Collective {
 public:
  virtual ~Collective() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // Every rank passes its own values; `all` receives every rank's, in rank order. counts[r] is rank r's
  // number of values, known to every rank (mine.size() == counts[rank()]).
  virtual void allgather(const std::vector<double>& mine, std::vector<double>& all,
                         const std::vector<std::size_t>& counts) = 0;
};

// The chunks: ⌈N / kShareChunks⌉ consecutive ids each, so kShareChunks of them for N ≥ 64² and fewer
// below (⌈N / ⌈N/64⌉⌉: 50 for N = 100). Rank r owns chunks [firstChunk(r), firstChunk(r + 1)).
inline constexpr std::size_t kShareChunks = 64;
struct ShareLayout {
  std::size_t n = 0;
  std::size_t chunkSize = 1;
  std::size_t chunks = 1;
  int ranks = 1;
  std::vector<int> owner;  // the rank of each chunk
  std::size_t firstChunk(int r) const noexcept {
    return static_cast<std::size_t>(r) * chunks / static_cast<std::size_t>(ranks);
  }
  std::size_t chunkOf(ParticleId i) const noexcept { return i / chunkSize; }
  ParticleId firstId(int r) const noexcept;  // the first particle of rank r (N for r = ranks)
  // Throws std::invalid_argument when there are more ranks than chunks, or N < 3.
  static ShareLayout of(std::size_t n, int ranks);
};

struct SharedSweep {
  std::vector<ProbeCurves> curves;
  std::vector<ProbeOptima> optima;
  // This rank's wall-clock seconds per stage, and its table rows and neighbour entries (what it holds).
  double densitySeconds = 0.0, neighbourSeconds = 0.0, curveSeconds = 0.0, optimaSeconds = 0.0;
  std::size_t rows = 0, entries = 0;
};

// The curves (computeCurves) and optima (findOptima) of the sweep on `grid`, every rank holding the density
// and pressure rows of its own particles and the probes, and each probe's own particles nearest first.
// Every rank calls it with the same arguments and gets the whole result. The optima are found probe after
// probe, every rank in step, each field between grid values summed by the chunks' owners. The bits are the
// same for any K on ranks of one kind of CPU (the sums' ISA is chosen per machine: FMA fuses on AVX2 and
// AVX-512). `control` reports progress; its cancel check is not used (one rank stopping alone would leave
// the others waiting in an exchange).
SharedSweep sharedSweep(const ParticleSet& particles, const IdList& probes, const HGrid& grid, KernelKind kernel,
                        const Polytrope& eos, const std::vector<Vec3>& exact, const OptimumOptions& options,
                        Collective& comm, const WorkControl& control = {});

}  // namespace sphx
