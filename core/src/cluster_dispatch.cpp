// Chooses the cluster-pair kernels once: the widest set both the build and the CPU have, or the one
// SPHX_ISA names (for tests and for timing one ISA against another).
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "cluster_kernels.hpp"

namespace sphx::cluster {

#ifndef SPHX_HAVE_AVX512
const Kernels* avx512::table() { return nullptr; }
#endif
#ifndef SPHX_HAVE_AVX2
const Kernels* avx2::table() { return nullptr; }
#endif

namespace {

const Kernels& choose() {
  // __builtin_cpu_supports reads what the CPU reports; the OS's saving of the wide registers is part
  // of what the kernel reports through it.
  const Kernels* wide = __builtin_cpu_supports("avx512f") ? avx512::table() : nullptr;
  const Kernels* mid = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") ? avx2::table() : nullptr;
  const Kernels* base = sse2::table();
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

const Kernels& kernels() {
  static const Kernels& k = choose();
  return k;
}

}  // namespace sphx::cluster
