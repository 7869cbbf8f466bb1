#include "sphx/probes.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

namespace sphx {

ProbeSet selectProbes(const Eigen::Ref<const Positions>& x, double rc, const ProbeSpec& spec) {
  const auto n = static_cast<std::size_t>(x.cols());
  ProbeSet out;
  std::vector<double> r(n);
  for (std::size_t i = 0; i < n; ++i) r[i] = x.col(static_cast<Eigen::Index>(i)).norm() / rc;
  IdList order(n);
  std::iota(order.begin(), order.end(), ParticleId{0});

  if (const auto* s = std::get_if<ShellProbes>(&spec)) {
    if (s->perShell == 0 || s->perShell > n)
      throw std::invalid_argument("probes per shell must be between 1 and N = " + std::to_string(n));
    for (std::size_t k = 0; k < s->shells.size(); ++k) {
      const double target = s->shells[k];
      // Ties in distance go to the lower id, so the choice is reproducible.
      std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(s->perShell), order.end(),
                        [&](ParticleId a, ParticleId b) {
                          const double da = std::fabs(r[a] - target);
                          const double db = std::fabs(r[b] - target);
                          return da < db || (da == db && a < b);
                        });
      for (std::size_t q = 0; q < s->perShell; ++q) {
        out.ids.push_back(order[q]);
        out.shell.push_back(static_cast<int>(k));
      }
    }
  } else if (const auto* spread = std::get_if<RadialSpread>(&spec)) {
    if (spread->count == 0 || spread->count > n)
      throw std::invalid_argument("the radial spread needs between 1 and N = " + std::to_string(n) + " probes");
    std::stable_sort(order.begin(), order.end(), [&](ParticleId a, ParticleId b) { return r[a] < r[b]; });
    for (std::size_t q = 0; q < spread->count; ++q) {
      const auto rank = static_cast<std::size_t>((static_cast<double>(q) + 0.5) * static_cast<double>(n) /
                                                 static_cast<double>(spread->count));
      out.ids.push_back(order[std::min(rank, n - 1)]);
      out.shell.push_back(-1);
    }
  } else if (const auto* e = std::get_if<ExplicitProbes>(&spec)) {
    for (const ParticleId id : e->ids)
      if (id >= n)
        throw std::invalid_argument("probe id " + std::to_string(id) + " is out of range: there are " +
                                    std::to_string(n) + " particles");
    out.ids = e->ids;
    out.shell.assign(e->ids.size(), -1);
  } else {
    out.ids = order;
    out.shell.assign(n, -1);
  }
  return out;
}

}  // namespace sphx
