#pragma once
// Numerical stability on stiff and extreme cases: the SPH ∇P/ρ of eq. (3) at chosen particles, in
// double as the estimators compute it, against the same sums recomputed in long double, and the
// condition of the sum, Σ|terms| / |Σ terms|, which is large near the centre where the exact field
// vanishes and the terms cancel. A compensated (Neumaier) double sum shows the digits compensation
// saves there.
#include <cstdint>
#include <string>
#include <vector>

#include "sphx/estimators.hpp"

namespace sphx {

struct PrecisionCheck {
  ParticleId id = 0;
  double r = 0.0;             // |x| of the particle
  std::uint32_t nNgb = 0;
  double condition = 0.0;     // Σ_j |t_j| / |Σ_j t_j| of eq. (3)'s terms (1 when they do not cancel)
  double relNaive = 0.0;      // |double sum − long double sum| / |long double sum|, terms in double
  double relCompensated = 0.0;  // the same for the Neumaier-compensated double sum
  double relEstimator = 0.0;  // sphPressureField's result against the long double sum
  double sphOverExact = 0.0;  // |sphPressureField| / |exact ∇P/ρ| (NaN where the exact field is 0)
  std::uint32_t flags = 0;    // decomposeError's flags against the exact field
  bool finite = true;         // every output finite, or NaN with a flag
};

// eq. (3) and eq. (4) at particle `id` with one h for all, in double and in long double, from the
// same neighbour lists, with any kernel (kernel.hpp; its long double form is the same template).
// Throws std::invalid_argument for an id out of range or h ≤ 0.
PrecisionCheck checkPrecision(const ParticleSet& particles, const Polytrope& eos, const PlummerModel& model, double h,
                              ParticleId id, KernelKind kernel = KernelKind::M4);

struct StabilityCase {
  std::string name;
  std::size_t n = 10000;
  double rc = 0.25;
  double gamma = 5.0 / 3.0;
  double hOverRc = 0.2;          // one h for all particles, h = hOverRc · r_c
  std::uint64_t seed = 1;
  bool particleAtCentre = false;  // particle 0 moved to exactly r = 0
  bool coincident = false;        // particles 1 … 9 moved onto particle 0
  bool outlier = false;           // the last particle moved to r = 1000 r_c
  KernelKind kernel = KernelKind::M4;
};

struct StabilityResult {
  StabilityCase c;
  std::vector<PrecisionCheck> probes;  // the particle nearest the centre, one near r_c, the outermost
  bool allFiniteOrFlagged = true;
  double worstRelEstimator = 0.0, worstRelNaive = 0.0, worstRelCompensated = 0.0;
  double centreCondition = 0.0;        // the condition at the particle nearest the centre
  double limitRatio = 0.0;             // |SPH| / |exact| at the probe nearest r = r_c (→ 0 as h → ∞, eq. (8))
};

StabilityResult runStabilityCase(const StabilityCase& c);

// The grid of the reproduction issue: r_c from 0.01 to 10, γ from 1.0001 to 5 and two below 2/3, N from
// 10² to 10⁶ (10⁵ when quick), h → 0 and h → ∞, a particle at the centre, coincident particles and an
// outlier at r ≫ r_c.
std::vector<StabilityCase> stabilityGrid(bool quick);

}  // namespace sphx
