#pragma once
// Sect. 4 of the paper: the Monte-Carlo estimate eq. (14) against SPH at arbitrary points, and the
// kernel-smoothed integrals their seed averages tend to.
//   E[MC](x)  = S(x) = ∫ (∇P/ρ)(r') W(x − r', h) d³r'                     (eq. (14) averaged)
//   E[SPH](x) ≈ S(x) + B(x),  B(x) = ∫ (A(x) − A(r')) ∇ρ(r') W(x − r', h) d³r',  A = P/ρ²   (eq. (15))
// B vanishes identically for P ∝ ρ² (A constant). Both integrals by Gauss–Legendre quadrature in
// spherical coordinates around x, split where the kernel changes piece (for eq. (2), s = h), for any kernel.
#include "sphx/eos.hpp"
#include "sphx/estimators.hpp"
#include "sphx/plummer.hpp"

namespace sphx {

Vec3 smoothedExactField(const PlummerModel& model, const Polytrope& eos, const Vec3& x, double h,
                        KernelKind kernel = KernelKind::M4);
Vec3 sphBiasEq15(const PlummerModel& model, const Polytrope& eos, const Vec3& x, double h,
                 KernelKind kernel = KernelKind::M4);

// eq. (3) at a point x that is not a particle: ρ̂(x) from eq. (4) (no self term), and each neighbour's
// ρ_j from eq. (4) with its self term; one h for all.
Vec3 sphFieldAtPoint(const ParticleSet& particles, const Polytrope& eos, double h, const Vec3& x,
                     KernelKind kernel = KernelKind::M4);

}  // namespace sphx
