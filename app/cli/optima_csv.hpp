#pragma once
// The optima columns of `sphx sweep --optima`, shared by `sphx study`'s results.csv.
#include <ostream>
#include <string>

#include "sphx/study.hpp"

namespace sphx::cli {

// The parameters the optima depend on (nn_window, emod_choice and, unless the caller's own columns name
// it, as sphx study's task columns do, the kernel) sit among the columns, after the E_mod optimum.
enum class KernelColumn : bool { Omit, Write };
// "id,shell,r,r_over_rc,h_Er,…,nn_window,emod_choice,kernel,…,crossings" (no line end).
std::string optimaHeader(KernelColumn kernel = KernelColumn::Write);
// Probe q of the study's optima as one row of those columns (no line end).
void writeOptimaRow(std::ostream& os, Study& study, std::size_t q, KernelColumn kernel = KernelColumn::Write);

}  // namespace sphx::cli
