// Chooses the cluster-pair kernels once: the widest set both the build and the CPU have, or the one
// SPHX_ISA names (for tests and for timing one ISA against another).
#include <array>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "cluster_kernels.hpp"

namespace sphx::cluster {

#ifndef SPHX_HAVE_AVX512
const Kernels* avx512::table(int) { return nullptr; }
#endif
#ifndef SPHX_HAVE_AVX2
const Kernels* avx2::table(int) { return nullptr; }
#endif

namespace {

const Kernels& choose(int kernel) {
  // __builtin_cpu_supports reads what the CPU reports; the OS's saving of the wide registers is part
  // of what the kernel reports through it.
  const Kernels* wide = __builtin_cpu_supports("avx512f") ? avx512::table(kernel) : nullptr;
  const Kernels* mid = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") ? avx2::table(kernel) : nullptr;
  const Kernels* base = sse2::table(kernel);
  const char* env = std::getenv("SPHX_ISA");
  const std::string want = env != nullptr ? env : "";
  if (want.empty()) return wide != nullptr ? *wide : mid != nullptr ? *mid : *base;
  const Kernels* pick = want == "avx512" ? wide : want == "avx2" ? mid : want == "sse2" ? base : nullptr;
  if (want != "avx512" && want != "avx2" && want != "sse2")
    throw std::runtime_error("SPHX_ISA must be avx512, avx2 or sse2, got '" + want + "'");
  if (pick == nullptr)
    throw std::runtime_error("SPHX_ISA=" + want + ": this CPU or this build has no such kernels");
  return *pick;
}

}  // namespace

const Kernels& kernels(int kernel) {
  static const std::array<const Kernels*, kKernelCount> k = [] {
    std::array<const Kernels*, kKernelCount> t{};
    for (int i = 0; i < kKernelCount; ++i) t[static_cast<std::size_t>(i)] = &choose(i);
    return t;
  }();
  if (kernel < 0 || kernel >= kKernelCount) throw std::runtime_error("no pair kernels for kernel " + std::to_string(kernel));
  return *k[static_cast<std::size_t>(kernel)];
}

}  // namespace sphx::cluster
