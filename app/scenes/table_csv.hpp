#pragma once
// CSV for the numbers behind a figure, shared by `sphx render --data` and the explorer's Export CSV.
#include <ostream>
#include <string>

#include "figure.hpp"

namespace sphx::scenes {

// A double with 17 significant digits (round-trips exactly); NaN is written "nan".
std::string formatNumber(double value);
// A header line, then one line per row: text columns first, then the numbers.
void writeCsv(std::ostream& os, const DataTable& table);

}  // namespace sphx::scenes
