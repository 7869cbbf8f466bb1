#include "sphx/kernel.hpp"

#include <stdexcept>

namespace sphx {

std::string kernelName(KernelKind k) {
  switch (k) {
    case KernelKind::M5: return "m5";
    case KernelKind::M6: return "m6";
    case KernelKind::WendlandC2: return "wendland-c2";
    case KernelKind::WendlandC4: return "wendland-c4";
    case KernelKind::WendlandC6: return "wendland-c6";
    case KernelKind::M4: break;
  }
  return "m4";
}

std::string kernelWords(KernelKind k) {
  switch (k) {
    case KernelKind::M5: return "quartic B-spline M5";
    case KernelKind::M6: return "quintic B-spline M6";
    case KernelKind::WendlandC2: return "Wendland C2";
    case KernelKind::WendlandC4: return "Wendland C4";
    case KernelKind::WendlandC6: return "Wendland C6";
    case KernelKind::M4: break;
  }
  return "cubic B-spline M4";
}

std::string kernelNames() {
  std::string s;
  for (const KernelKind k : kKernelKinds) s.append(s.empty() ? "" : ", ").append(kernelName(k));
  return s;
}

KernelKind parseKernel(const std::string& name) {
  for (const KernelKind k : kKernelKinds)
    if (kernelName(k) == name) return k;
  throw std::invalid_argument("unknown kernel '" + name + "'; the kernels are " + kernelNames());
}

KernelConstants kernelConstants(KernelKind k) {
  return withKernel(k, []<class K>(K) {
    return KernelConstants{K::kSupport, K::kNorm, K::kInvNorm, K::template f<double>(0.0)};
  });
}

}  // namespace sphx
