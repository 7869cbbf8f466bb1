#pragma once
// Particle positions sampling the Plummer sphere, eq. (13).
#include <cstdint>

#include "sphx/plummer.hpp"
#include "sphx/types.hpp"

namespace sphx {

// N points sampling `model` (its r_c and optional truncation radius), from a uniform point r̄ in the
// unit ball mapped along its own direction so that the enclosed mass fraction is |r̄|³, eq. (13).
// With q = |r̄|² · q(r_t) the map is closed form: r = r_c √(q / (1 − q)), so the position is
// r̄ · r_c √(q(r_t)) / √(1 − q). It uses only +, −, ×, ÷ and √ (correctly rounded in IEEE 754) on
// SplitMix64 draws, so a seed gives bit-identical particles everywhere. Throws on n == 0.
Positions samplePlummer(const PlummerModel& model, std::size_t n, std::uint64_t seed);

}  // namespace sphx
