#pragma once
// The optima columns of `sphx sweep --optima`, shared by `sphx study`'s results.csv.
#include <ostream>
#include <string>

#include "sphx/study.hpp"

namespace sphx::cli {

// "id,shell,r,r_over_rc,h_Er,…,crossings" (no line end).
std::string optimaHeader();
// Probe q of the study's optima as one row of those columns (no line end).
void writeOptimaRow(std::ostream& os, Study& study, std::size_t q);

}  // namespace sphx::cli
