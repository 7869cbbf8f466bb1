#pragma once
// How each particle's kernel size h is chosen.
#include <cstddef>
#include <variant>
#include <vector>

#include "sphx/neighbours.hpp"
#include "sphx/types.hpp"

namespace sphx {

// One h for every particle, as in the paper's Sect. 3.1.
struct UniformH {
  double h;
};
// "Usual SPH": each particle's h encloses a fixed number of other particles within 2h.
struct FixedNeighbours {
  std::size_t count;
};
using SmoothingRule = std::variant<UniformH, FixedNeighbours>;

// The fixed-count rule: given the distances of the count-th and (count+1)-th nearest other particle,
// 2h lies midway between them, so exactly `count` others are within 2h (unless the two tie).
constexpr double hForNeighbourCount(double countth, double next) noexcept { return 0.25 * (countth + next); }

// The h of each listed particle. For FixedNeighbours, 2h is the midpoint between the count-th and the
// (count+1)-th nearest other particle, so exactly `count` others lie within 2h unless those two
// distances tie. Throws std::invalid_argument for h ≤ 0, count == 0, count ≥ N − 1, or where more than
// count + 1 particles coincide (h would be 0).
std::vector<double> smoothingLengths(const NeighbourIndex& index, const SmoothingRule& rule,
                                     const IdList& which);

// Validates the rule against N without computing anything; throws as smoothingLengths does.
void checkSmoothingRule(const SmoothingRule& rule, std::size_t n);

}  // namespace sphx
