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


// The K smallest d² from particles of one j-cluster (each itself included, at 0) over the leaves of the
// k-d tree of BucketTree, whose subtrees' boxes hold only their own points: no point outside a subtree
// lies nearer to a point inside its box than the box's faces. Walks go from a leaf up, into each sibling
// subtree nearer than the cut, and stop where every point within the cut of the box searched for lies
// inside the subtree searched. Every prune compares a gap computed in d²'s order (which never exceeds a
// d² of the points beyond it, in floating point) with the cut, so nothing below the cut is missed.
struct KnnWalk {
  const KnnTree& t;
  double lo[3], hi[3];  // the box searched around: one particle, or a j-cluster's
  double cut;

  // gap² from the box to node b's box.
  double gap2(std::int32_t b) const {
    double g[3];
    for (int k = 0; k < 3; ++k) {
      const double below = t.lo[k][b] - hi[k], above = lo[k] - t.hi[k][b];
      g[k] = below > 0.0 ? below : (above > 0.0 ? above : 0.0);
    }
    return (g[0] * g[0] + g[1] * g[1]) + g[2] * g[2];
  }
  // The smallest gap² from the box (inside node b's) to b's faces.
  double inside2(std::int32_t b) const {
    double m = __builtin_huge_val();
    for (int k = 0; k < 3; ++k) {
      const double below = lo[k] - t.lo[k][b], above = t.hi[k][b] - hi[k];
      const double g = below < above ? below : above;
      m = g * g < m ? g * g : m;
    }
    return m;
  }
  // Calls visit(j) for every leaf of subtree b nearer than the cut (which visit may lower), nearer child
  // first.
  template <class Visit>
  void down(std::int32_t b, Visit& visit) {
    std::int32_t node[128];
    double gap[128];
    int top = 0;
    node[top] = b;
    gap[top++] = gap2(b);
    while (top > 0) {
      --top;
      const std::int32_t a = node[top];
      if (!(gap[top] < cut)) continue;
      if (t.left[a] < 0) {
        visit(t.first[a]);
        continue;
      }
      const std::int32_t l = t.left[a], r = t.right[a];
      const double gl = gap2(l), gr = gap2(r);
      const bool leftFirst = gl <= gr;
      node[top] = leftFirst ? r : l;
      gap[top++] = leftFirst ? gr : gl;
      node[top] = leftFirst ? l : r;
      gap[top++] = leftFirst ? gl : gr;
    }
  }
  // From j-cluster j's leaf (which holds the box) up.
  template <class Visit>
  void up(std::size_t j, Visit& visit) {
    std::int32_t at = t.leafOf[j];
    visit(j);
    while (t.parent[at] >= 0 && !(inside2(at) >= cut)) {
      const std::int32_t parent = t.parent[at];
      down(t.left[parent] == at ? t.right[parent] : t.left[parent], visit);
      at = parent;
    }
  }
};

// The (k+1)-th smallest of a[0 … m) (k < m) in outer and the k-th in inner (−∞ for k = 0). a and tmp
// (room for m + L each) are overwritten. Three-way partitions around a median of three, each a pass of
// compress stores (no branch per value), until 16 or fewer are left, whose ranks are counted (no branch
// either).
void kthPair(double* a, std::size_t m, std::size_t k, double* tmp, double& inner, double& outer) {
  double* src = a;
  double* other = tmp;
  double below = -__builtin_huge_val();  // the largest value set aside below the range left
  while (m > 16) {
    const double x = src[0], y = src[m / 2], z = src[m - 1];
    const double pivot = x < y ? (y < z ? y : (x < z ? z : x)) : (x < z ? x : (y < z ? z : y));
    const V pv = splat(pivot);
    std::size_t nl = 0, ng = 0, r = 0;
    for (; r + L <= m; r += L) {  // the larger ones move down within src: never past what is read
      const V v = load(src + r);
      nl += compress(v, pv, other + nl);
      ng += compressAbove(v, pv, src + ng);
    }
    for (; r < m; ++r) {
      const double v = src[r];
      if (v < pivot) other[nl++] = v;
      if (pivot < v) src[ng++] = v;
    }
    const std::size_t eq = m - nl - ng;
    if (k < nl) {
      double* t = src;
      src = other;
      other = t;
      m = nl;
    } else if (k < nl + eq) {
      outer = pivot;
      if (k > nl) {
        inner = pivot;
      } else {
        double big = below;
        for (std::size_t l = 0; l < nl; ++l) big = other[l] > big ? other[l] : big;
        inner = big;
      }
      return;
    } else {
      double big = pivot;
      if (eq == 0) {
        big = below;
        for (std::size_t l = 0; l < nl; ++l) big = other[l] > big ? other[l] : big;
      }
      below = big;
      k -= nl + eq;
      m = ng;
    }
  }
  // The rest by counts: the (k+1)-th smallest is the value v with #(< v) ≤ k < #(≤ v), counted for a
  // vector of values at a time. Padded with +∞ to whole vectors (src has room), which no count includes
  // and no lane of the result can be.
  for (std::size_t l = m; l < (m + L - 1) / L * L; ++l) src[l] = __builtin_huge_val();
  const std::size_t vectors = (m + L - 1) / L;
  const V none = splat(-__builtin_huge_val()), kv = splat(static_cast<double>(k)), k1 = kv - 1.0;
  V kth = none, kth1 = none;
  for (std::size_t v = 0; v < vectors; ++v) {
    const V y = load(src + v * L);
    V lt = V{}, le = V{};
    for (std::size_t i = 0; i < m; ++i) {
      const V x = splat(src[i]);
      lt += x < y ? splat(1.0) : V{};
      le += x <= y ? splat(1.0) : V{};
    }
    kth = lt <= kv && kv < le && kth < y ? y : kth;
    kth1 = lt <= k1 && k1 < le && kth1 < y ? y : kth1;
  }
  double a0 = kth[0], a1 = kth1[0];
  for (int l = 1; l < L; ++l) {
    a0 = kth[l] > a0 ? kth[l] : a0;
    a1 = kth1[l] > a1 ? kth1[l] : a1;
  }
  outer = a0;
  inner = k >= 1 ? a1 : below;
}

// The leaves one particle's search scanned and the least d² in each, up to `cap` of them (more: the
// count says cap + 1 and the rest are dropped).
struct KnnLeaves {
  std::uint32_t* leaf;
  double* least;
  std::uint32_t count, cap;
  void add(std::uint32_t j, V d2) {
    if (count < cap) {
      double m = d2[0];
      for (int l = 1; l < L; ++l) m = d2[l] < m ? d2[l] : m;
      leaf[count] = j;
      least[count] = m;
      ++count;
    } else {
      count = cap + 1;
    }
  }
};

// One particle's d² below a cut, kept in buf (room for cap + kJ; two more such areas follow it for the
// selection); once K are held the cut is lowered to their K-th smallest whenever the buffer fills (or at
// once while there was no cut), keeping the values below it and the K-th.
struct KnnKeep {
  const Arrays& p;
  V qx, qy, qz;
  double* buf;
  std::size_t n, K, cap;
  double& cut;
  KnnLeaves* rec;  // where the leaves scanned go (null: nowhere)

  void scan(std::size_t j) {
    const V vc = splat(cut);
    V least = splat(__builtin_huge_val());
    for (std::size_t l = j * kJ; l < (j + 1) * kJ; l += L) {
      const V d2 = dist2(qx - load(p.x + l), qy - load(p.y + l), qz - load(p.z + l));
      n += compress(d2, vc, buf + n);
      least = d2 < least ? d2 : least;
    }
    if (rec != nullptr) rec->add(static_cast<std::uint32_t>(j), least);
    if (n >= K && (n + kJ > cap || !(cut < __builtin_huge_val()))) {
      double* copy = buf + cap + kJ;
      for (std::size_t l = 0; l < n; ++l) copy[l] = buf[l];
      double inner = 0.0, outer = 0.0;
      kthPair(copy, n, K - 1, copy + cap + kJ, inner, outer);
      const V vo = splat(outer);
      std::size_t kept = 0, l = 0;
      for (; l + L <= n; l += L) kept += compress(load(buf + l), vo, buf + kept);
      for (; l < n; ++l) {
        const double v = buf[l];
        buf[kept] = v;
        kept += v < outer ? 1U : 0U;
      }
      while (kept < K) buf[kept++] = outer;
      cut = outer;
      n = K;
    }
  }
  void operator()(std::size_t j) { scan(j); }
};

// The result for one particle from its kept values (n ≥ K).
inline void kthOf(double* buf, std::size_t n, std::size_t K, std::size_t cap, double& inner2, double& outer2) {
  kthPair(buf, n, K - 1, buf + cap + kJ, inner2, outer2);
}

// One particle alone, from no cut (exact whatever the guess before).
void nearestOne(const Arrays& p, const KnnTree& t, std::size_t i, std::size_t K, double* buf, KnnLeaves* rec,
                double& inner2, double& outer2, double& cut) {
  KnnWalk w{t, {p.x[i], p.y[i], p.z[i]}, {p.x[i], p.y[i], p.z[i]}, __builtin_huge_val()};
  KnnKeep keep{p, splat(p.x[i]), splat(p.y[i]), splat(p.z[i]), buf, 0, K, 2 * K + 2 * kJ, w.cut, rec};
  if (rec != nullptr) rec->count = 0;
  w.up(i / kJ, keep);
  cut = w.cut;
  if (keep.n < K) {  // fewer than K finite d²: the others are so far that d² overflows
    inner2 = outer2 = __builtin_huge_val();
    return;
  }
  kthOf(buf, keep.n, K, keep.cap, inner2, outer2);
}

// Every leaf of subtree `start` of the tree's 8-wide form nearer than the cut to q, but those under
// child `skip`: each node tests its 8 children's boxes at once, and each leaf is scanned as soon as it is
// met (so the cut may fall on the way).
void wideDown(const KnnTree& t, const double q[3], KnnKeep& keep, std::int32_t start, std::int32_t skip) {
  std::int32_t stack[512];
  double gaps[512];
  int top = 0;
  stack[top] = start;
  gaps[top++] = 0.0;
  const V qv[3] = {splat(q[0]), splat(q[1]), splat(q[2])};
  while (top > 0) {
    --top;
    if (!(gaps[top] < keep.cut)) continue;
    const std::int32_t node = stack[top];
    const double* box = t.wideBox + static_cast<std::size_t>(node) * 48;
    const std::int32_t* child = t.wideChild + static_cast<std::size_t>(node) * 8;
    double g[8];
    unsigned near = 0;
    const V cut = splat(keep.cut);
    for (int l = 0; l < 8; l += L) {
      V gk[3];
      for (int k = 0; k < 3; ++k) {
        const V below = load(box + 8 * k + l) - qv[k], above = qv[k] - load(box + 24 + 8 * k + l);
        const V zero = V{};
        const V m = below > above ? below : above;
        gk[k] = m > zero ? m : zero;
      }
      const V d = (gk[0] * gk[0] + gk[1] * gk[1]) + gk[2] * gk[2];
      __builtin_memcpy(g + l, &d, sizeof d);
      near |= lanesBelow(d, cut) << static_cast<unsigned>(l);
    }
    while (near != 0U) {
      const unsigned sl = static_cast<unsigned>(__builtin_ctz(near));
      near &= near - 1U;
      const std::int32_t c = child[sl];
      if (c == kNoChild) continue;  // its +∞ gap never passes; checked anyway, as leaf 0 must not be read twice
      if (c < 0) {
        if (g[sl] < keep.cut) keep.scan(static_cast<std::size_t>(-1 - c));
      } else if (c != skip) {
        stack[top] = c;
        gaps[top++] = g[sl];
      }
    }
  }
}

// From the wide node above q's own leaf j up: each node's other children in turn, until every point
// within the cut of q lies inside the subtree searched (a point outside a subtree lies beyond its box's
// faces).
void wideUp(const KnnTree& t, const double q[3], std::size_t j, KnnKeep& keep) {
  std::int32_t at = t.wideLeafParent[j];
  wideDown(t, q, keep, at, -1);
  for (;;) {
    const double* own = t.wideOwnBox + static_cast<std::size_t>(at) * 6;
    double inside = __builtin_huge_val();
    for (int k = 0; k < 3; ++k) {
      const double below = q[k] - own[k], above = own[3 + k] - q[k];
      const double gap = below < above ? below : above;
      inside = gap * gap < inside ? gap * gap : inside;
    }
    const std::int32_t up = t.wideParent[at];
    if (inside >= keep.cut || up < 0) return;
    wideDown(t, q, keep, up, at);
    at = up;
  }
}

// Particle by particle along the curve: a cut a little above the K-th d² of the particle before
// (1.5 times it; 4.5 and 13.5 times it where fewer than K lie below), the 8-wide tree searched from the
// node above the particle's own leaf up (wideUp); the first particle, and one still short, is searched
// alone from its own leaf up with no cut.
void nearest(const Arrays& p, const KnnTree& t, std::size_t first, std::size_t last, std::size_t K, double* scratch,
             const KnnOut& out) {
  double* buf = scratch;
  double guess2 = 0.0;
  for (std::size_t i = first; i < last; ++i) {
    const std::size_t at = i - first;
    double& in = out.inner2[at];
    double& o = out.outer2[at];
    KnnLeaves rec{out.leaf + at * out.slot, out.least + at * out.slot, 0, static_cast<std::uint32_t>(out.slot)};
    KnnLeaves* r = out.slot > 0 ? &rec : nullptr;
    bool found = false;
    const double q[3] = {p.x[i], p.y[i], p.z[i]};
    for (double grow = 1.5; guess2 > 0.0 && !found && grow < 20.0; grow *= 3.0) {
      double cut = grow * guess2;
      KnnKeep keep{p, splat(q[0]), splat(q[1]), splat(q[2]), buf, 0, K, 2 * K + 2 * kJ, cut, r};
      rec.count = 0;
      wideUp(t, q, i / kJ, keep);
      if (keep.n >= K) {
        kthOf(buf, keep.n, K, keep.cap, in, o);
        out.cut[at] = cut;
        found = true;
      }
    }
    if (!found) nearestOne(p, t, i, K, buf, r, in, o, out.cut[at]);
    if (r != nullptr) out.leaves[at] = rec.count;
    guess2 = o < __builtin_huge_val() ? o : 0.0;
  }
}

void rangesNear(const KnnTree& t, const double lo[3], const double hi[3], double r2, std::uint32_t from,
                std::vector<std::uint32_t>& out) {
  // A stack of nodes to open (≥ 0) and of ranges to emit (−1, with its ends), pushed in reverse slot
  // order so that they come off it in curve order.
  std::int32_t node[512];
  std::uint32_t rlo[512], rhi[512];
  int top = 0;
  node[top++] = 0;
  V alo[3], ahi[3];
  for (int k = 0; k < 3; ++k) alo[k] = splat(lo[k]), ahi[k] = splat(hi[k]);
  const V vr2 = splat(r2), zero = V{};
  while (top > 0) {
    --top;
    if (node[top] < 0) {
      if (!out.empty() && out.back() == rlo[top]) {
        out.back() = rhi[top];  // adjacent along the curve: one longer contiguous run
      } else {
        out.push_back(rlo[top]);
        out.push_back(rhi[top]);
      }
      continue;
    }
    const auto at = static_cast<std::size_t>(node[top]);
    const double* box = t.wideBox + at * 48;
    unsigned near = 0, inside = 0;
    for (int l = 0; l < 8; l += L) {
      V gap2 = zero, out2 = zero;
      for (int k = 0; k < 3; ++k) {
        const V clo = load(box + 8 * k + l), chi = load(box + 24 + 8 * k + l);
        // the gap between the boxes, and how far the child sticks out of [lo, hi] (every point of it
        // lies within that of the box)
        const V a = clo - ahi[k], b = alo[k] - chi, c = alo[k] - clo, d = chi - ahi[k];
        V g = a > b ? a : b, o = c > d ? c : d;
        g = g > zero ? g : zero;
        o = o > zero ? o : zero;
        gap2 += g * g;
        out2 += o * o;
      }
      near |= lanesBelow(gap2, vr2) << static_cast<unsigned>(l);
      inside |= lanesBelow(out2, vr2) << static_cast<unsigned>(l);
    }
    for (int sl = 7; sl >= 0; --sl) {
      if (((near >> sl) & 1U) == 0U) continue;
      const std::size_t slot = at * 8 + static_cast<std::size_t>(sl);
      const std::int32_t c = t.wideChild[slot];
      if (c == kNoChild || t.wideHi[slot] <= from) continue;
      if (c < 0 || ((inside >> sl) & 1U) != 0U) {
        node[top] = -1;
        rlo[top] = std::max(t.wideLo[slot], from);
        rhi[top++] = t.wideHi[slot];
      } else {
        node[top++] = c;
      }
    }
  }
}

template <class Shape>
constexpr Kernels kTable{kIsaName,      &boxFilter,     &density<Shape>, &force<Shape>, &densitySym<Shape>, &forceSym<Shape>,
                         &etaSums<Shape>,   &prune,         &keepBelow,  &kernelSums<Shape>,
                         &nearest,       &rangesNear};

// In the order of KernelKind.
constexpr const Kernels* kTables[kKernelCount] = {&kTable<M4>,         &kTable<M5>,         &kTable<M6>,
                                                  &kTable<WendlandC2>, &kTable<WendlandC4>, &kTable<WendlandC6>};

}  // namespace

const Kernels* table(int kernel) { return kTables[kernel]; }
