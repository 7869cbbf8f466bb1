// The cluster-pair kernels' body, included by one translation unit per instruction set after it has
// defined, inside namespace sphx::cluster::<isa>:
//   V                      a GCC vector of L doubles (one register of the ISA);
//   V fmadd(V a, V b, V c) a·b + c, fused where the ISA has it;
//   V sqrtOf(V u)          √u, correctly rounded (the ISA's square root);
//   std::size_t compress(V d2, V cut, double* out)  stores the lanes with d2 < cut at out, in lane
//                          order, and returns how many (out has room for L);
//   std::size_t compressAbove(V v, V p, double* out)  the same for the lanes with p < v;
//   unsigned lanesBelow(V a, V b)  bit l set where a[l] < b[l];
//   std::size_t indices(unsigned keep, std::uint32_t base, std::uint32_t* out)  stores base + l for the
//                          set bits l < L of keep at out, in order, and returns how many (out has room
//                          for 8).
// Nothing here may use the standard library: its inline functions would be emitted with this unit's
// target flags and could be picked by the linker for other units.
//
// The pair terms, with v = r/h and u = v² = d²/h², for each kernel of kernel.hpp (the shapes below); for
// eq. (2):
//   f(v)   = 1 − u(3/2 − 3v/4)        v < 1,   (2 − v)³/4        1 ≤ v < 2;
//   f'(v)/v = −3 + 9v/4               v < 1,   −3(2 − v)²/(4v)   1 ≤ v < 2.
// A term counts where d² < (ζh)² (s2, set by the caller), the test the oracle and the neighbour lists use,
// on the same d² bits: (Δx² + Δy²) + Δz², never fused. The piece is chosen by u against its boundaries².
// Every kernel function is a template over the shape; the table of each shape is one entry of kTables.

namespace {

constexpr int L = sizeof(V) / sizeof(double);

inline V load(const double* p) {
  V v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
inline V splat(double a) { return V{} + a; }
inline double hsum(V v) {
  double s = 0.0;
  for (int l = 0; l < L; ++l) s += v[l];
  return s;
}
// d² of one vector of candidates, in the oracle's order, without contraction (the unit is built with
// -ffp-contract=off; fmadd is the only fused operation).
inline V dist2(V dx, V dy, V dz) { return (dx * dx + dy * dy) + dz * dz; }

// v and 1/v from u = d²/h²: v as an exact square root and 1/v as a division, both on the divider, which
// runs beside the vector pipes (a reciprocal square root with Newton steps costs 8 to 10 operations on
// them; where only v is used the division is never computed). 10⁻³⁰ is added so that the particle
// itself (u = 0, whose terms do not depend on v) gets a finite 1/v; it moves v by at most 10⁻¹⁵ of the
// support's smallest scale. Lanes outside the support may get anything: every use of them is masked by a
// select.
struct Scaled {
  V v, inv;
};
inline Scaled scaled(V u) {
  const V v = sqrtOf(u + 1e-30);
  return {v, 1.0 / v};
}

// The kernels' shapes (kernel.hpp), each f(u, v) and g = f'(v)/v from u = v², v and 1/v, the piece
// chosen by u against the squared boundaries. Lanes outside the support may give anything (masked).
struct M4 {  // eq. (2)
  static V f(V u, V v) {
    const V t = 2.0 - v;
    const V inner = 1.0 - u * fmadd(splat(-0.75), v, splat(1.5));
    const V outer = 0.25 * (t * t * t);
    return u < 1.0 ? inner : outer;
  }
  static V g(V u, V v, V inv) {
    const V t = 2.0 - v;
    const V inner = fmadd(splat(2.25), v, splat(-3.0));
    const V outer = (-0.75 * (t * t)) * inv;
    return u < 1.0 ? inner : outer;
  }
};
struct M5 {  // (5/2 − v)⁴ − 5(3/2 − v)⁴ + 10(1/2 − v)⁴; 115/8 − 15v² + 6v⁴ on v < 1/2
  static V f(V u, V v) {
    const V a = 2.5 - v, b = 1.5 - v;
    const V a2 = a * a, b2 = b * b;
    const V inner = 115.0 / 8.0 + u * (-15.0 + 6.0 * u);
    const V outer = a2 * a2;
    const V mid = outer - 5.0 * (b2 * b2);
    return u < 0.25 ? inner : u < 2.25 ? mid : outer;
  }
  static V g(V u, V v, V inv) {
    const V a = 2.5 - v, b = 1.5 - v;
    const V inner = -30.0 + 24.0 * u;
    const V outer = -4.0 * (a * a * a);
    const V mid = outer + 20.0 * (b * b * b);
    return u < 0.25 ? inner : (u < 2.25 ? mid : outer) * inv;
  }
};
struct M6 {  // (3 − v)⁵ − 6(2 − v)⁵ + 15(1 − v)⁵; 66 − 60v² + 30v⁴ − 10v⁵ on v < 1
  static V f(V u, V v) {
    const V a = 3.0 - v, b = 2.0 - v;
    const V a2 = a * a, b2 = b * b;
    const V inner = 66.0 + u * (-60.0 + u * (30.0 - 10.0 * v));
    const V outer = a2 * a2 * a;
    const V mid = outer - 6.0 * (b2 * b2 * b);
    return u < 1.0 ? inner : u < 4.0 ? mid : outer;
  }
  static V g(V u, V v, V inv) {
    const V a = 3.0 - v, b = 2.0 - v;
    const V a2 = a * a, b2 = b * b;
    const V inner = -120.0 + u * (120.0 - 50.0 * v);
    const V outer = -5.0 * (a2 * a2);
    const V mid = outer + 30.0 * (b2 * b2);
    return u < 1.0 ? inner : (u < 4.0 ? mid : outer) * inv;
  }
};
struct WendlandC2 {  // t⁴(1 + 2v), t = 1 − v/2
  static V f(V, V v) {
    const V t = 1.0 - 0.5 * v, t2 = t * t;
    return t2 * t2 * (1.0 + 2.0 * v);
  }
  static V g(V, V v, V) {
    const V t = 1.0 - 0.5 * v;
    return -5.0 * (t * t * t);
  }
};
struct WendlandC4 {  // t⁶(1 + 3v + 35v²/12)
  static V f(V, V v) {
    const V t = 1.0 - 0.5 * v, t2 = t * t;
    return t2 * t2 * t2 * (1.0 + v * (3.0 + (35.0 / 12.0) * v));
  }
  static V g(V, V v, V) {
    const V t = 1.0 - 0.5 * v, t2 = t * t;
    return (-7.0 / 3.0) * (t2 * t2 * t) * (2.0 + 5.0 * v);
  }
};
struct WendlandC6 {  // t⁸(1 + 4v + 25v²/4 + 4v³)
  static V f(V, V v) {
    const V t = 1.0 - 0.5 * v, t2 = t * t, t4 = t2 * t2;
    return t4 * t4 * (1.0 + v * (4.0 + v * (6.25 + 4.0 * v)));
  }
  static V g(V, V v, V) {
    const V t = 1.0 - 0.5 * v, t2 = t * t, t4 = t2 * t2;
    return -2.75 * (t4 * t2 * t) * (2.0 + v * (7.0 + 8.0 * v));
  }
};

template <class Shape>
void density(const Arrays& p, std::size_t c, const std::uint32_t* js, std::size_t nj, double sum[kI],
             double count[kI]) {
  V xi[kI], yi[kI], zi[kI], ih2[kI], s2[kI], acc[kI], cnt[kI];
  for (std::size_t q = 0; q < kI; ++q) {
    const std::size_t i = c * kI + q;
    xi[q] = splat(p.x[i]);
    yi[q] = splat(p.y[i]);
    zi[q] = splat(p.z[i]);
    ih2[q] = splat(p.ih[i] * p.ih[i]);
    s2[q] = splat(p.s2[i]);
    acc[q] = V{};
    cnt[q] = V{};
  }
  const V zero = V{}, one = splat(1.0);
  for (std::size_t r = 0; r < nj; ++r) {
    const std::size_t end = (static_cast<std::size_t>(js[r]) + 1) * kJ;
    for (std::size_t j = static_cast<std::size_t>(js[r]) * kJ; j < end; j += L) {
      const V xj = load(p.x + j), yj = load(p.y + j), zj = load(p.z + j), mj = load(p.m + j);
      for (std::size_t q = 0; q < kI; ++q) {
        const V d2 = dist2(xi[q] - xj, yi[q] - yj, zi[q] - zj);
        const V u = d2 * ih2[q];
        const Scaled s = scaled(u);
        acc[q] = d2 < s2[q] ? fmadd(mj, Shape::f(u, s.v), acc[q]) : acc[q];
        cnt[q] += d2 < s2[q] ? one : zero;
      }
    }
  }
  for (std::size_t q = 0; q < kI; ++q) {
    sum[q] = hsum(acc[q]);
    count[q] = hsum(cnt[q]);
  }
}

template <class Shape>
void force(const Arrays& p, std::size_t c, const std::uint32_t* js, std::size_t nj, double out[kI][3]) {
  V xi[kI], yi[kI], zi[kI], ih2[kI], s2[kI], ai[kI], sx[kI], sy[kI], sz[kI];
  for (std::size_t q = 0; q < kI; ++q) {
    const std::size_t i = c * kI + q;
    xi[q] = splat(p.x[i]);
    yi[q] = splat(p.y[i]);
    zi[q] = splat(p.z[i]);
    ih2[q] = splat(p.ih[i] * p.ih[i]);
    s2[q] = splat(p.s2[i]);
    ai[q] = splat(p.a[i]);
    sx[q] = sy[q] = sz[q] = V{};
  }
  const V zero = V{};
  for (std::size_t r = 0; r < nj; ++r) {
    const std::size_t end = (static_cast<std::size_t>(js[r]) + 1) * kJ;
    for (std::size_t j = static_cast<std::size_t>(js[r]) * kJ; j < end; j += L) {
      const V xj = load(p.x + j), yj = load(p.y + j), zj = load(p.z + j), mj = load(p.m + j), aj = load(p.a + j);
      for (std::size_t q = 0; q < kI; ++q) {
        const V dx = xi[q] - xj, dy = yi[q] - yj, dz = zi[q] - zj;
        const V d2 = dist2(dx, dy, dz);
        const V u = d2 * ih2[q];
        const Scaled s = scaled(u);
        const V w = d2 < s2[q] ? (mj * (ai[q] + aj)) * Shape::g(u, s.v, s.inv) : zero;
        sx[q] = fmadd(w, dx, sx[q]);
        sy[q] = fmadd(w, dy, sy[q]);
        sz[q] = fmadd(w, dz, sz[q]);
      }
    }
  }
  for (std::size_t q = 0; q < kI; ++q) {
    out[q][0] = hsum(sx[q]);
    out[q][1] = hsum(sy[q]);
    out[q][2] = hsum(sz[q]);
  }
}

inline void store(double* p, V v) { __builtin_memcpy(p, &v, sizeof v); }
inline V lanes() {
  V lane;
  for (int l = 0; l < L; ++l) lane[l] = l;
  return lane;
}

template <class Shape>
void densitySym(const Arrays& p, std::size_t c, const std::uint32_t* js, std::size_t nj, double* jRho, double* jCount,
                double sum[kI], double count[kI]) {
  V xi[kI], yi[kI], zi[kI], mi[kI], id[kI], acc[kI], cnt[kI];
  for (std::size_t q = 0; q < kI; ++q) {
    const std::size_t i = c * kI + q;
    xi[q] = splat(p.x[i]);
    yi[q] = splat(p.y[i]);
    zi[q] = splat(p.z[i]);
    mi[q] = splat(p.m[i]);
    id[q] = splat(static_cast<double>(i));
    acc[q] = V{};
    cnt[q] = V{};
  }
  const V ih2 = splat(p.ih[c * kI] * p.ih[c * kI]), s2 = splat(p.s2[c * kI]), zero = V{}, one = splat(1.0);
  const V lane = lanes();
  const std::size_t own = c * kI / kJ;
  for (std::size_t r = 0; r < nj; ++r) {
    const std::size_t j0 = static_cast<std::size_t>(js[r]) * kJ;
    const bool diagonal = js[r] == own;
    for (std::size_t j = j0; j < j0 + kJ; j += L) {
      const V xj = load(p.x + j), yj = load(p.y + j), zj = load(p.z + j), mj = load(p.m + j);
      const V jid = lane + static_cast<double>(j);
      V jacc = V{}, jcnt = V{};
      for (std::size_t q = 0; q < kI; ++q) {
        const V d2 = dist2(xi[q] - xj, yi[q] - yj, zi[q] - zj);
        const V u = d2 * ih2;
        const auto in = diagonal ? (d2 < s2 && jid > id[q]) : (d2 < s2);
        const V w = in ? Shape::f(u, scaled(u).v) : zero;
        const V c1 = in ? one : zero;
        acc[q] = fmadd(mj, w, acc[q]);
        jacc = fmadd(mi[q], w, jacc);
        cnt[q] += c1;
        jcnt += c1;
      }
      store(jRho + j, load(jRho + j) + jacc);
      store(jCount + j, load(jCount + j) + jcnt);
    }
  }
  for (std::size_t q = 0; q < kI; ++q) {
    sum[q] = hsum(acc[q]);
    count[q] = hsum(cnt[q]);
  }
}

template <class Shape>
void forceSym(const Arrays& p, std::size_t c, const std::uint32_t* js, std::size_t nj, double* jx, double* jy,
              double* jz, double out[kI][3]) {
  V xi[kI], yi[kI], zi[kI], mi[kI], ai[kI], id[kI], sx[kI], sy[kI], sz[kI];
  for (std::size_t q = 0; q < kI; ++q) {
    const std::size_t i = c * kI + q;
    xi[q] = splat(p.x[i]);
    yi[q] = splat(p.y[i]);
    zi[q] = splat(p.z[i]);
    mi[q] = splat(p.m[i]);
    ai[q] = splat(p.a[i]);
    id[q] = splat(static_cast<double>(i));
    sx[q] = sy[q] = sz[q] = V{};
  }
  const V ih2 = splat(p.ih[c * kI] * p.ih[c * kI]), s2 = splat(p.s2[c * kI]), zero = V{};
  const V lane = lanes();
  const std::size_t own = c * kI / kJ;
  for (std::size_t r = 0; r < nj; ++r) {
    const std::size_t j0 = static_cast<std::size_t>(js[r]) * kJ;
    const bool diagonal = js[r] == own;
    for (std::size_t j = j0; j < j0 + kJ; j += L) {
      const V xj = load(p.x + j), yj = load(p.y + j), zj = load(p.z + j), mj = load(p.m + j), aj = load(p.a + j);
      const V jid = lane + static_cast<double>(j);
      V gx = V{}, gy = V{}, gz = V{};
      for (std::size_t q = 0; q < kI; ++q) {
        const V dx = xi[q] - xj, dy = yi[q] - yj, dz = zi[q] - zj;
        const V d2 = dist2(dx, dy, dz);
        const V u = d2 * ih2;
        const Scaled s = scaled(u);
        const V g = (ai[q] + aj) * Shape::g(u, s.v, s.inv);
        const auto in = diagonal ? (d2 < s2 && jid > id[q]) : (d2 < s2);
        const V w = in ? g : zero;
        const V wi = mj * w, wj = mi[q] * w;
        sx[q] = fmadd(wi, dx, sx[q]);
        sy[q] = fmadd(wi, dy, sy[q]);
        sz[q] = fmadd(wi, dz, sz[q]);
        gx = fmadd(wj, dx, gx);
        gy = fmadd(wj, dy, gy);
        gz = fmadd(wj, dz, gz);
      }
      store(jx + j, load(jx + j) - gx);
      store(jy + j, load(jy + j) - gy);
      store(jz + j, load(jz + j) - gz);
    }
  }
  for (std::size_t q = 0; q < kI; ++q) {
    out[q][0] = hsum(sx[q]);
    out[q][1] = hsum(sy[q]);
    out[q][2] = hsum(sz[q]);
  }
}

template <class Shape>
void etaSums(const Arrays& p, std::size_t c, const std::uint32_t* js, std::size_t nj, double S[kI], double D[kI]) {
  V xi[kI], yi[kI], zi[kI], ih2[kI], s2[kI], accS[kI], accD[kI];
  for (std::size_t q = 0; q < kI; ++q) {
    const std::size_t i = c * kI + q;
    xi[q] = splat(p.x[i]);
    yi[q] = splat(p.y[i]);
    zi[q] = splat(p.z[i]);
    ih2[q] = splat(p.ih[i] * p.ih[i]);
    s2[q] = splat(p.s2[i]);
    accS[q] = accD[q] = V{};
  }
  const V zero = V{};
  for (std::size_t r = 0; r < nj; ++r) {
    const std::size_t j0 = static_cast<std::size_t>(js[r]) * kJ;
    for (std::size_t j = j0; j < j0 + kJ; j += L) {
      const V xj = load(p.x + j), yj = load(p.y + j), zj = load(p.z + j), mj = load(p.m + j);
      for (std::size_t q = 0; q < kI; ++q) {
        const V d2 = dist2(xi[q] - xj, yi[q] - yj, zi[q] - zj);
        const V u = d2 * ih2[q];
        const Scaled s = scaled(u);
        const auto in = d2 < s2[q];
        accS[q] = fmadd(in ? mj : zero, in ? Shape::f(u, s.v) : zero, accS[q]);
        accD[q] = fmadd(in ? mj : zero, in ? (u * Shape::g(u, s.v, s.inv)) : zero, accD[q]);
      }
    }
  }
  for (std::size_t q = 0; q < kI; ++q) {
    S[q] = hsum(accS[q]);
    D[q] = hsum(accD[q]);
  }
}

std::size_t boxFilter(const BoxArrays& b, const double lo[3], const double hi[3], double r2,
                      const std::uint32_t* ranges, std::size_t nRanges, std::uint32_t* out) {
  V ilo[3], ihi[3];
  for (int k = 0; k < 3; ++k) {
    ilo[k] = splat(lo[k]);
    ihi[k] = splat(hi[k]);
  }
  const V vr2 = splat(r2), zero = V{};
  std::size_t m = 0;
  for (std::size_t r = 0; r < nRanges; ++r) {
    const std::size_t end = ranges[2 * r + 1];
    for (std::size_t j = ranges[2 * r]; j < end; j += L) {
      V d2 = zero;
      for (int k = 0; k < 3; ++k) {
        const V below = load(b.lo[k] + j) - ihi[k], above = ilo[k] - load(b.hi[k] + j);
        V gap = below > above ? below : above;
        gap = gap > zero ? gap : zero;
        d2 += gap * gap;
      }
      const unsigned valid = end - j >= static_cast<std::size_t>(L) ? (1U << L) - 1U : (1U << (end - j)) - 1U;
      m += indices(lanesBelow(d2, vr2) & valid, static_cast<std::uint32_t>(j), out + m);
    }
  }
  return m;
}

std::size_t prune(const Arrays& p, std::size_t c, const std::uint32_t* cand, std::size_t n, std::uint32_t* out) {
  V xi[kI], yi[kI], zi[kI], s2[kI];
  for (std::size_t q = 0; q < kI; ++q) {
    const std::size_t i = c * kI + q;
    xi[q] = splat(p.x[i]);
    yi[q] = splat(p.y[i]);
    zi[q] = splat(p.z[i]);
    s2[q] = splat(p.s2[i]);
  }
  std::size_t k = 0;
  for (std::size_t r = 0; r < n; ++r) {
    const std::size_t j0 = static_cast<std::size_t>(cand[r]) * kJ;
    unsigned hits = 0;
    for (std::size_t j = j0; j < j0 + kJ; j += L) {
      const V xj = load(p.x + j), yj = load(p.y + j), zj = load(p.z + j);
      for (std::size_t q = 0; q < kI; ++q) hits |= lanesBelow(dist2(xi[q] - xj, yi[q] - yj, zi[q] - zj), s2[q]);
    }
    out[k] = cand[r];
    k += hits != 0 ? 1 : 0;
  }
  return k;
}

std::size_t keepBelow(const Arrays& p, double xi, double yi, double zi, const std::uint32_t* js, std::size_t nj,
                      double cut, double* out) {
  const V vx = splat(xi), vy = splat(yi), vz = splat(zi), vc = splat(cut);
  std::size_t k = 0;
  for (std::size_t r = 0; r < nj; ++r) {
    const std::size_t j0 = static_cast<std::size_t>(js[r]) * kJ;
    for (std::size_t j = j0; j < j0 + kJ; j += L) {
      const V d2 = dist2(vx - load(p.x + j), vy - load(p.y + j), vz - load(p.z + j));
      k += compress(d2, vc, out + k);
    }
  }
  return k;
}

template <class Shape>
void kernelSums(const Arrays& p, double xi, double yi, double zi, double ih, double s2, const std::uint32_t* js,
                std::size_t nj, double& S, double& D) {
  const V vx = splat(xi), vy = splat(yi), vz = splat(zi), vih2 = splat(ih * ih), vs2 = splat(s2), zero = V{};
  V accS = V{}, accD = V{};
  for (std::size_t r = 0; r < nj; ++r) {
    const std::size_t j0 = static_cast<std::size_t>(js[r]) * kJ;
    for (std::size_t j = j0; j < j0 + kJ; j += L) {
      const V d2 = dist2(vx - load(p.x + j), vy - load(p.y + j), vz - load(p.z + j));
      const V mj = load(p.m + j);
      const V u = d2 * vih2;
      const Scaled s = scaled(u);
      // Selects on both factors: outside the support (the padding lanes above all) the spline may be
      // NaN, and 0 · NaN is not 0.
      const auto in = d2 < vs2;
      accS = fmadd(in ? mj : zero, in ? Shape::f(u, s.v) : zero, accS);
      accD = fmadd(in ? mj : zero, in ? (u * Shape::g(u, s.v, s.inv)) : zero, accD);
    }
  }
  S = hsum(accS);
  D = hsum(accD);
}


#include "cluster_search_body.inc"

template <class Shape>
constexpr Kernels kTable{kIsaName,      &boxFilter,     &density<Shape>, &force<Shape>, &densitySym<Shape>, &forceSym<Shape>,
                         &etaSums<Shape>,   &prune,         &keepBelow,  &kernelSums<Shape>,
                         &nearest,       &rangesNear};

// In the order of KernelKind.
constexpr const Kernels* kTables[kKernelCount] = {&kTable<M4>,         &kTable<M5>,         &kTable<M6>,
                                                  &kTable<WendlandC2>, &kTable<WendlandC4>, &kTable<WendlandC6>};

}  // namespace

const Kernels* table(int kernel) { return kTables[kernel]; }
