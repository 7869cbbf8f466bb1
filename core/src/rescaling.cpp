// A study's results at another r_c, total mass M or K (sphx/study.hpp, README "Scaling"): every length
// scales by s, the SPH and exact ∇P/ρ alike by κ μ^(γ−1) s^(2−3γ).
#include <cmath>
#include <vector>

#include "sphx/study.hpp"

namespace sphx {

double Rescaling::field() const noexcept {
  return K * std::pow(mass, gamma - 1.0) * std::pow(length, 2.0 - 3.0 * gamma);
}
double Rescaling::density() const noexcept { return mass / (length * length * length); }

void rescale(Optimum& o, const Rescaling& s) noexcept {
  o.h *= s.length;
  o.field *= s.field();
}

void rescale(std::vector<ProbeCurves>& curves, const Rescaling& s) {
  const double f = s.field();
  for (ProbeCurves& c : curves) {
    c.exact *= f;
    c.curve.tailBound *= f;
    for (Vec3& v : c.curve.field) v *= f;
  }
}

void rescale(std::vector<ProbeOptima>& optima, const Rescaling& s) {
  for (ProbeOptima& o : optima) {
    for (Optimum* x : {&o.byEr, &o.byEmod, &o.globalEr, &o.globalEmod}) rescale(*x, s);
    for (Crossing& c : o.crossings) c.h *= s.length;
  }
}

void rescale(std::vector<DoubleKernelEstimate>& estimates, const Rescaling& s) {
  const double f = s.field();
  for (DoubleKernelEstimate& d : estimates) {
    d.hMod *= s.length;
    d.hDir *= s.length;
    d.field *= f;
  }
}

}  // namespace sphx
