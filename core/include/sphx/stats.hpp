#pragma once
// Small order statistics over samples that may hold NaN (undefined values are skipped, not counted).
#include <vector>

namespace sphx {

// The q-quantile (0 ≤ q ≤ 1) of the finite values, by linear interpolation between order statistics
// (Hyndman & Fan type 7, as numpy's default); NaN if no value is finite.
double quantile(std::vector<double> values, double q);
inline double median(std::vector<double> values) { return quantile(std::move(values), 0.5); }

}  // namespace sphx
