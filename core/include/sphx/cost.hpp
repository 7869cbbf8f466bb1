#pragma once
// What a sweep will cost before it runs, and what memory this process may still take.
//
// Memory is the sum of the arrays each stage allocates, exact once the grid is planned (planSweepGrid):
//   neighbourhoods  P · (N−1) · 52 B (id, d², r, m u⃗/r, ln r) + P · K · 4 B (N_n counts)
//   densities       2 tables of ⌈K/8⌉·8 · N doubles (ln ρ and its slope), pressure one more
//   curves          P · K · 64 B
// with the particles and the largest transient (each thread's sort buffers). The Study keeps every
// stage, so the peak is their sum. Time is from per-operation costs measured on the reference machine
// (README "Cost estimates"; `sphx bench cost` compares them with a run), divided among the threads:
//   neighbourhoods  250 ns per (probe, particle)  — the distances, a 64-bit radix sort, ln r and u⃗
//   densities       2.9 ns per distance (N²) + 50 ns per (particle, grid value)
//   pressure        16 ns per (particle, grid value)
//   curves          1.4 ns per neighbour term, about 0.14 · P · N · (main grid) terms
//   optima          25 ns · (1 + main grid/1000) per (probe, particle)
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphx/kernel.hpp"
#include "sphx/sweep.hpp"

namespace sphx {

// Work estimated above this many seconds is announced with its estimate (CLI line, explorer status bar).
inline constexpr double kLongWorkSeconds = 2.0;

struct StageCost {
  const char* stage = "";  // the name the stage reports progress under (sphx/cancel.hpp)
  double seconds = 0.0;
  std::uint64_t bytes = 0;  // what it keeps
};

struct SweepCost {
  std::size_t n = 0, probes = 0, gridSize = 0, mainSize = 0;
  int threads = 1;
  std::vector<StageCost> stages;  // neighbourhoods, densities, pressure, curves, optima
  std::uint64_t particleBytes = 0, transientBytes = 0;  // the positions and masses; the largest transient
  std::uint64_t peakBytes = 0;  // every stage's arrays at once, the particles and the transient
  double seconds() const;
};

// For a sweep of n particles and `probes` probes over `grid`, run on `threads` threads, with `kernel`:
// its density table costs what bench/bench_sweep.cpp measured against M4's (the densities stage alone,
// N = 10⁴, 2 threads, medians of 3): wendland-c2 1.8×, c4 2.1×, c6 2.3×, m6 3.9×, m5 4.7×.
SweepCost sweepCost(std::size_t n, std::size_t probes, const HGrid& grid, int threads,
                    KernelKind kernel = KernelKind::M4);

// "1.6 GB", "820 MB", "12 kB"; "4.2 s", "3 min 10 s", "2 h 05 min".
std::string formatBytes(std::uint64_t bytes);
std::string formatSeconds(double seconds);
// "N = 100000, 90 probes, 458 h values" and that with ": about 19 s and 1.6 GB"
std::string describeSweep(const SweepCost& c);
std::string describeCost(const SweepCost& c);

// The memory this process may still allocate: the lowest of MemAvailable (/proc/meminfo), the room
// left under its cgroup's memory limit (v2 memory.max or v1 memory.limit_in_bytes, at every level of
// its cgroup path) and the room left under its address-space and data limits (RLIMIT_AS, RLIMIT_DATA,
// less 72 MB per thread for each thread's stack and malloc arena). `source` names the lowest.
struct MemoryLimit {
  std::uint64_t bytes = UINT64_MAX;
  std::string source = "no limit";
};
MemoryLimit availableMemory(int threads);
// A size line of /proc/self/status ("VmRSS", "VmHWM", "VmSize", …) in bytes; 0 if absent.
std::uint64_t processStatusBytes(const char* key);

// "2000000000", "1.5G", "800M", "64k" (powers of 1000) or "2GiB", "512MiB" (powers of 1024); throws
// std::invalid_argument saying what is accepted.
std::uint64_t parseByteSize(const std::string& text);

// A computation refused before it allocated: its estimate exceeds the limit.
class MemoryRefused : public std::runtime_error {
 public:
  MemoryRefused(const std::string& what, std::uint64_t need, const MemoryLimit& limit);
  std::uint64_t need() const noexcept { return m_need; }
  const MemoryLimit& limit() const noexcept { return m_limit; }

 private:
  std::uint64_t m_need;
  MemoryLimit m_limit;
};
// Throws MemoryRefused ("<what> needs about 3.2 GB, more than the 2.0 GB available (MemAvailable)")
// when need > limit.bytes.
void requireMemory(const std::string& what, std::uint64_t need, const MemoryLimit& limit);

}  // namespace sphx
