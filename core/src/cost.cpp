// Cost estimates and the memory left to this process (sphx/cost.hpp).
#include "sphx/cost.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <regex>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

namespace sphx {

namespace {

constexpr double kNs = 1e-9;
constexpr std::uint64_t kPerThreadVirtual = 72ULL << 20U;  // an 8 MB stack and a 64 MB malloc arena

}  // namespace

double SweepCost::seconds() const {
  double s = 0.0;
  for (const StageCost& c : stages) s += c.seconds;
  return s;
}

namespace {
double densityFactor(KernelKind k) {
  switch (k) {
    case KernelKind::M5: return 4.7;
    case KernelKind::M6: return 3.9;
    case KernelKind::WendlandC2: return 1.8;
    case KernelKind::WendlandC4: return 2.1;
    case KernelKind::WendlandC6: return 2.3;
    case KernelKind::M4: break;
  }
  return 1.0;
}
}  // namespace

SweepCost sweepCost(std::size_t n, std::size_t probes, const HGrid& grid, int threads, KernelKind kernel) {
  SweepCost c;
  c.n = n;
  c.probes = probes;
  c.gridSize = grid.size();
  c.mainSize = grid.mainSize();
  c.threads = std::max(threads, 1);
  const double t = c.threads;
  const double N = static_cast<double>(n), P = static_cast<double>(probes), K = static_cast<double>(grid.size());
  const double kPadded = std::ceil(K / static_cast<double>(kSweepBlock)) * static_cast<double>(kSweepBlock);
  const double others = N > 1.0 ? N - 1.0 : 0.0;
  const double main = static_cast<double>(grid.mainSize());
  const auto bytes = [](double b) { return static_cast<std::uint64_t>(std::ceil(b)); };
  const double table = kPadded * N * 8.0;
  c.stages = {
      {"neighbourhoods", 250.0 * kNs * P * N / t, bytes(P * (others * 52.0 + K * 4.0))},
      {"densities", densityFactor(kernel) * (2.9 * kNs * N * N + 50.0 * kNs * N * K) / t, bytes(2.0 * table)},
      {"pressure", 16.0 * kNs * N * K / t, bytes(table)},
      {"curves", 1.4 * kNs * 0.14 * P * N * main / t, bytes(P * K * 64.0)},
      {"optima", 25.0 * kNs * (1.0 + main / 1000.0) * P * N / t, bytes(P * 4096.0)},
  };
  // The particles (positions and masses) and the largest transient: each thread's distances, keys, ids
  // and radix buffers while the neighbourhoods are sorted (28 B per other particle), or its distance
  // buffers and the positions' copy while the densities are summed.
  c.particleBytes = bytes(N * 32.0);
  c.transientBytes = bytes(std::max(t * others * 28.0, t * N * 20.0 + N * 24.0));
  c.peakBytes = c.particleBytes + c.transientBytes;
  for (const StageCost& s : c.stages) c.peakBytes += s.bytes;
  return c;
}

std::string formatBytes(std::uint64_t bytes) {
  const double b = static_cast<double>(bytes);
  char buf[32];
  if (b >= 1e9)
    std::snprintf(buf, sizeof buf, "%.1f GB", b / 1e9);
  else if (b >= 1e6)
    std::snprintf(buf, sizeof buf, "%.0f MB", b / 1e6);
  else
    std::snprintf(buf, sizeof buf, "%.0f kB", std::max(1.0, b / 1e3));
  return buf;
}

std::string formatSeconds(double s) {
  char buf[32];
  if (!(s >= 0.0) || !std::isfinite(s)) return "?";
  if (s < 10.0)
    std::snprintf(buf, sizeof buf, "%.1f s", s);
  else if (s < 120.0)
    std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 7200.0)
    std::snprintf(buf, sizeof buf, "%.0f min %02.0f s", std::floor(s / 60.0), std::floor(std::fmod(s, 60.0)));
  else
    std::snprintf(buf, sizeof buf, "%.0f h %02.0f min", std::floor(s / 3600.0), std::floor(std::fmod(s, 3600.0) / 60.0));
  return buf;
}

std::string describeSweep(const SweepCost& c) {
  std::ostringstream os;
  os << "N = " << c.n << ", " << c.probes << " probes, " << c.gridSize << " h values";
  return os.str();
}

std::string describeCost(const SweepCost& c) {
  return describeSweep(c) + ": about " + formatSeconds(c.seconds()) + " and " + formatBytes(c.peakBytes);
}

namespace {

std::uint64_t readNumber(const std::string& path, bool& ok) {
  std::ifstream f(path);
  std::string word;
  ok = static_cast<bool>(f >> word) && !word.empty() && word != "max" &&
       std::all_of(word.begin(), word.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
  return ok ? std::stoull(word) : 0;
}

void lower(MemoryLimit& l, std::uint64_t bytes, const std::string& source) {
  if (bytes < l.bytes) l = {bytes, source};
}

// The room left under a limit file and its usage file, at `dir` and every parent below `root`.
void cgroupRoom(MemoryLimit& l, const std::string& root, std::string dir, const char* limitFile,
                const char* usageFile, const char* name) {
  while (true) {
    bool okL = false, okU = false;
    const std::uint64_t limit = readNumber(root + dir + "/" + limitFile, okL);
    const std::uint64_t used = readNumber(root + dir + "/" + usageFile, okU);
    // cgroup v1 reports "no limit" as a number near 2⁶³.
    if (okL && okU && limit < (1ULL << 62U)) lower(l, limit > used ? limit - used : 0, std::string("cgroup ") + name);
    if (dir.empty() || dir == "/") break;
    dir = dir.substr(0, dir.find_last_of('/'));
  }
}

}  // namespace

std::uint64_t processStatusBytes(const char* key) {
  std::ifstream f("/proc/self/status");
  std::string line;
  const std::string k = std::string(key) + ":";
  while (std::getline(f, line))
    if (line.rfind(k, 0) == 0) return std::stoull(line.substr(k.size())) * 1024ULL;
  return 0;
}

MemoryLimit availableMemory(int threads) {
  MemoryLimit l;
  {
    std::ifstream f("/proc/meminfo");
    std::string key;
    std::uint64_t kb = 0;
    std::string unit;
    while (f >> key >> kb) {
      std::getline(f, unit);
      if (key == "MemAvailable:") lower(l, kb * 1024ULL, "MemAvailable");
    }
  }
  {
    std::ifstream f("/proc/self/cgroup");
    std::string line;
    while (std::getline(f, line)) {
      // "0::/path" (v2) or "N:memory:/path" (v1)
      const auto a = line.find(':'), b = line.find(':', a + 1);
      if (a == std::string::npos || b == std::string::npos) continue;
      const std::string controllers = line.substr(a + 1, b - a - 1), path = line.substr(b + 1);
      if (controllers.empty())
        cgroupRoom(l, "/sys/fs/cgroup", path == "/" ? "" : path, "memory.max", "memory.current", "memory.max");
      else if (controllers.find("memory") != std::string::npos)
        cgroupRoom(l, "/sys/fs/cgroup/memory", path == "/" ? "" : path, "memory.limit_in_bytes",
                   "memory.usage_in_bytes", "memory.limit_in_bytes");
    }
  }
  const std::uint64_t reserve = static_cast<std::uint64_t>(std::max(threads, 1)) * kPerThreadVirtual;
  const auto rlimitRoom = [&](int resource, const char* statusKey, const char* name) {
    rlimit r{};
    if (getrlimit(resource, &r) != 0 || r.rlim_cur == RLIM_INFINITY) return;
    const std::uint64_t used = processStatusBytes(statusKey) + reserve;
    lower(l, r.rlim_cur > used ? r.rlim_cur - used : 0, name);
  };
  rlimitRoom(RLIMIT_AS, "VmSize", "address-space limit (ulimit -v)");
  rlimitRoom(RLIMIT_DATA, "VmData", "data limit (ulimit -d)");
  return l;
}

std::uint64_t parseByteSize(const std::string& text) {
  static const std::regex re(R"(\s*([0-9]+(\.[0-9]*)?([eE][0-9]+)?)\s*(|[kKMGT]|[kKMGT]B|[KMGT]iB|B)\s*)");
  std::smatch m;
  if (!std::regex_match(text, m, re))
    throw std::invalid_argument("a memory size is a number of bytes, optionally with k, M, G, T (powers of 1000) "
                                "or KiB, MiB, GiB, TiB (powers of 1024), not '" + text + "'");
  const std::string unit = m[4];
  double scale = 1.0;
  if (!unit.empty() && unit != "B") {
    const std::string prefixes = "KMGT";
    const auto power = prefixes.find(static_cast<char>(std::toupper(static_cast<unsigned char>(unit[0])))) + 1;
    scale = std::pow(unit.size() == 3 ? 1024.0 : 1000.0, static_cast<double>(power));
  }
  double v = 0.0;
  try {
    v = std::stod(m[1]) * scale;
  } catch (const std::out_of_range&) {
    v = std::numeric_limits<double>::infinity();
  }
  if (!(v >= 1.0) || !(v < 1.8e19))
    throw std::invalid_argument("a memory size must lie between 1 byte and 18 EB, not '" + text + "'");
  return static_cast<std::uint64_t>(v);
}

MemoryRefused::MemoryRefused(const std::string& what, std::uint64_t need, const MemoryLimit& limit)
    : std::runtime_error(what), m_need(need), m_limit(limit) {}

void requireMemory(const std::string& what, std::uint64_t need, const MemoryLimit& limit) {
  if (need <= limit.bytes) return;
  throw MemoryRefused(what + " needs about " + formatBytes(need) + ", more than the " + formatBytes(limit.bytes) +
                          " available (" + limit.source + ")",
                      need, limit);
}

}  // namespace sphx
