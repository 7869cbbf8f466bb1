#pragma once
// The sweep's field between grid values, shared by the curves (sweep_field.cpp) and the optimum search
// (sweep_optima.cpp). Private to the core.
#include <limits>
#include <vector>

#include "sphx/sweep.hpp"

namespace sphx::detail {

// A = K ρ^(γ−2) over one grid cell [h_k, h_{k+1}) of a probe, for the probe and its `count` nearest
// neighbours: the node values and the products value × d ln ρ/d ln h at both ends, one array each
// (nearest first), so that many evaluations inside one cell (Brent's) stream them instead of gathering.
struct CellTerms {
  std::size_t k = HGrid::npos;
  double self[4] = {};
  std::vector<double> a0, as0, a1, as1;  // A and A·d ln ρ/d ln h at h_k and at h_{k+1}
};

void fillCellTerms(const SweepContext& c, std::size_t p, std::size_t k, std::size_t count, CellTerms& out);

// eq. (3) at h inside the cell of `cell`: A by cubic Hermite in t = ln h over [ln h_k, ln h_{k+1}], of
// width Δ = ln 2 / m, from its node values and its slopes (γ − 2)·A·d ln ρ/d ln h.
Vec3 fieldInCell(const SweepContext& c, std::size_t p, const CellTerms& cell, double h);

// sweepFieldAt for many h of one probe: the terms of the last two cells visited are kept, in storage that
// outlives the probe (a thread reuses it for its next probe, so the arrays are not allocated again).
class ProbeFieldAt {
 public:
  ProbeFieldAt(const SweepContext& c, std::size_t p, CellTerms (&cells)[2]) : m_c(c), m_p(p), m_cells(cells) {
    m_cells[0].k = m_cells[1].k = HGrid::npos;
  }
  Vec3 operator()(double h) {
    const std::size_t k = m_c.geometry.grid.cellOf(h);
    if (k == HGrid::npos) return Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    CellTerms* cell = m_cells[0].k == k ? &m_cells[0] : m_cells[1].k == k ? &m_cells[1] : nullptr;
    if (cell == nullptr) {
      cell = &m_cells[m_next];
      m_next ^= 1U;
      fillCellTerms(m_c, m_p, k, m_c.geometry.probes[m_p].inside[k + 1], *cell);
    }
    return fieldInCell(m_c, m_p, *cell, h);
  }

 private:
  const SweepContext& m_c;
  std::size_t m_p;
  CellTerms (&m_cells)[2];
  unsigned m_next = 0;
};

}  // namespace sphx::detail
