#pragma once
// Which particles a study looks at: the paper's shells, a radial spread, explicit ids, or all N.
#include <variant>
#include <vector>

#include "sphx/types.hpp"

namespace sphx {

// The `perShell` particles nearest to each shell r/r_c = s (the paper: 30 around 0, 1 and 2).
struct ShellProbes {
  std::size_t perShell = 30;
  std::vector<double> shells = {0.0, 1.0, 2.0};
  auto operator<=>(const ShellProbes&) const = default;
};
// `count` particles spread in radius: the particles at radial ranks (i + 1/2) N / count (the paper: 100).
struct RadialSpread {
  std::size_t count = 100;
  auto operator<=>(const RadialSpread&) const = default;
};
struct ExplicitProbes {
  IdList ids;
  auto operator<=>(const ExplicitProbes&) const = default;
};
struct EveryParticle {
  auto operator<=>(const EveryParticle&) const = default;
};
using ProbeSpec = std::variant<ShellProbes, RadialSpread, ExplicitProbes, EveryParticle>;

struct ProbeSet {
  IdList ids;
  std::vector<int> shell;  // index into ShellProbes::shells, or -1
};

// Throws std::invalid_argument for ids ≥ N, or more probes per shell (or in the spread) than particles.
// Shell probes are ordered by shell, then by distance to the shell; a particle nearest to two shells is
// given to both.
ProbeSet selectProbes(const Eigen::Ref<const Positions>& x, double rc, const ProbeSpec& spec);

}  // namespace sphx
