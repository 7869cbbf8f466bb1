#include "sphx/kernel.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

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

namespace {

using Poly = std::vector<double>;

Poly times(const Poly& a, const Poly& b) {
  Poly out(a.size() + b.size() - 1, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j) out[i + j] += a[i] * b[j];
  return out;
}
Poly power(const Poly& a, int n) {
  Poly out{1.0};
  for (int i = 0; i < n; ++i) out = times(out, a);
  return out;
}

// Σ c_k (b_k − v)ⁿ over the terms with b_k > v, piece by piece between the b_k; in powers of v − mid
// where aboutMiddle (b − v = (b − mid) − (v − mid)).
std::vector<KernelPiece> truncatedPowers(int n, std::vector<std::pair<double, double>> terms, bool aboutMiddle) {
  std::sort(terms.begin(), terms.end(), [](const auto& x, const auto& y) { return x.second < y.second; });
  std::vector<KernelPiece> out;
  double lo = 0.0;
  for (std::size_t i = 0; i < terms.size(); ++i) {
    Poly f(static_cast<std::size_t>(n) + 1, 0.0);
    const double mid = aboutMiddle ? 0.5 * (lo + terms[i].second) : 0.0;
    for (std::size_t j = i; j < terms.size(); ++j) {
      const Poly t = power({terms[j].second - mid, -1.0}, n);
      for (std::size_t p = 0; p < t.size(); ++p) f[p] += terms[j].first * t[p];
    }
    out.push_back({lo, terms[i].second, f});
    lo = terms[i].second;
  }
  return out;
}

// (1 − v/2)ⁿ P(v) on [0, 2), in powers of v − mid where aboutMiddle (mid = 1): 1 − v/2 = (1 − mid/2) − u/2
// and P(mid + u) by Horner's rule in u.
KernelPiece wendland(int n, const Poly& p, bool aboutMiddle) {
  const double mid = aboutMiddle ? 1.0 : 0.0;
  Poly q{p.back()};
  for (std::size_t i = p.size() - 1; i-- > 0;) {
    q = times(q, {mid, 1.0});
    q[0] += p[i];
  }
  return {0.0, 2.0, times(power({1.0 - 0.5 * mid, -0.5}, n), q)};
}

}  // namespace

std::vector<KernelPiece> kernelPieces(KernelKind k, bool aboutMiddle) {
  switch (k) {
    case KernelKind::M5: return truncatedPowers(4, {{1.0, 2.5}, {-5.0, 1.5}, {10.0, 0.5}}, aboutMiddle);
    case KernelKind::M6: return truncatedPowers(5, {{1.0, 3.0}, {-6.0, 2.0}, {15.0, 1.0}}, aboutMiddle);
    case KernelKind::WendlandC2: return {wendland(4, {1.0, 2.0}, aboutMiddle)};
    case KernelKind::WendlandC4: return {wendland(6, {1.0, 3.0, 35.0 / 12.0}, aboutMiddle)};
    case KernelKind::WendlandC6: return {wendland(8, {1.0, 4.0, 6.25, 4.0}, aboutMiddle)};
    case KernelKind::M4: break;
  }
  return truncatedPowers(3, {{0.25, 2.0}, {-1.0, 1.0}}, aboutMiddle);
}

KernelConstants kernelConstants(KernelKind k) {
  return withKernel(k, []<class K>(K) {
    return KernelConstants{K::kSupport, K::kNorm, K::kInvNorm, K::template f<double>(0.0)};
  });
}

std::vector<double> kernelBreaks(KernelKind k) {
  return withKernel(k, []<class K>(K) { return std::vector<double>(K::kBreaks.begin(), K::kBreaks.end()); });
}

}  // namespace sphx
