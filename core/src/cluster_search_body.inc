// The tree walks of the cluster kernels' body (cluster_kernels_body.inc includes this after its pair
// kernels, inside the same namespace, so every helper there is in scope): the exact k-nearest search
// (Kernels::nearest) and the pair lists' candidate walk (Kernels::rangesNear). The same rule as there:
// nothing from the standard library.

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

std::size_t rangesNear(const KnnTree& t, const double lo[3], const double hi[3], double r2, std::uint32_t from,
                       std::uint32_t* out) {
  std::size_t m = 0;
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
      if (m > 0 && out[m - 1] == rlo[top]) {
        out[m - 1] = rhi[top];  // adjacent along the curve: one longer contiguous run
      } else {
        out[m++] = rlo[top];
        out[m++] = rhi[top];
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
        rlo[top] = t.wideLo[slot] > from ? t.wideLo[slot] : from;
        rhi[top++] = t.wideHi[slot];
      } else {
        node[top++] = c;
      }
    }
  }
  return m;
}
