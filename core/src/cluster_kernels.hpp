#pragma once
// Private to the whole-field engine: the cluster-pair kernels, one set per instruction set, chosen at
// run time. They are built in their own translation units (cluster_kernels_{avx512,avx2,sse2}.cpp),
// each with its own target flags, from one body (cluster_kernels_body.inc); this header is all those
// units share with the rest of the core, so nothing compiled for a wider ISA leaks into it.
//
// Layout (BucketTree): particles in the order of a k-d split (the "curve order") and padded to a multiple of kJ with
// lanes at 10³⁰⁰ (d² to them overflows, failing every d² < s² test) and zero mass. An i-cluster is kI consecutive
// particles, a j-cluster kJ; a pair list holds, per i-cluster, ranges [lo, hi) of j-cluster indices.
#include <cstddef>
#include <cstdint>

namespace sphx::cluster {

inline constexpr std::size_t kI = 4;  // particles per i-cluster: their sums live in registers
inline constexpr std::size_t kJ = 8;  // particles per j-cluster: one AVX-512 vector of doubles
// One set of pair kernels per smoothing kernel, indexed by sphx::KernelKind's value (m4, m5, m6,
// wendland-c2, -c4, -c6). An int here: this header is included by the ISA units, which must not pull in
// the standard library's inline functions.
inline constexpr int kKernelCount = 6;

// Padded, sorted arrays. ih = 1/h and s2 = (2h)² per particle (0 on padding lanes); a = P/ρ².
struct Arrays {
  const double* x;
  const double* y;
  const double* z;
  const double* m;
  const double* a;
  const double* ih;
  const double* s2;
};

// The j-clusters' bounding boxes as arrays (lo x, lo y, lo z, hi x, hi y, hi z), padded by kJ entries.
struct BoxArrays {
  const double* lo[3];
  const double* hi[3];
};

// The lanes of `keep` where lo < hi, stored at out in lane order, one lane at a time (for the ISAs
// without a compress instruction); returns how many. A template, so each ISA's unit instantiates its own.
template <class V>
inline std::size_t compressWhereBelow(V keep, V lo, V hi, double* out) {
  std::size_t k = 0;
  for (std::size_t l = 0; l < sizeof(V) / sizeof(double); ++l) {
    out[k] = keep[l];
    k += lo[l] < hi[l] ? 1 : 0;
  }
  return k;
}

// base + l for the lanes l of a vector V whose bit is set in `keep`, stored at out in lane order (for the
// ISAs without a compress instruction); returns how many. A template, so each ISA's unit instantiates its
// own: the V types differ per ISA (an inline function shared by the units could be linked from one built
// with wider flags).
template <class V>
inline std::size_t indicesWhere(unsigned keep, std::uint32_t base, std::uint32_t* out) {
  std::size_t k = 0;
  for (std::size_t l = 0; l < sizeof(V) / sizeof(double); ++l) {
    out[k] = base + static_cast<std::uint32_t>(l);
    k += (keep >> l) & 1U;
  }
  return k;
}

// An empty slot of the 8-wide tree (never a leaf: leaves are −1 − j, j < 2³¹ − 1).
inline constexpr std::int32_t kNoChild = -2147483647 - 1;

// The k-d tree over the j-clusters (BucketTree), its nodes as arrays: box, children (−1 for a leaf),
// parent (−1 for the root), a leaf's j-cluster; and each j-cluster's leaf.
struct KnnTree {
  const double* lo[3];
  const double* hi[3];
  const std::int32_t* left;
  const std::int32_t* right;
  const std::int32_t* parent;
  const std::uint32_t* first;
  const std::int32_t* leafOf;
  // The same tree 8 wide (three levels in one): per node its children's boxes (lo x, y, z then hi x, y,
  // z, 8 each; empty slots lo = +∞, hi = −∞) and the children (≥ 0 a node, < 0 leaf j as −1 − j,
  // kNoChild an empty slot). Node 0 is the root.
  const double* wideBox;
  const std::int32_t* wideChild;
  // Per node its children's j-cluster ranges [wideLo, wideHi), 8 each.
  const std::uint32_t* wideLo;
  const std::uint32_t* wideHi;
  // Per wide node its parent (−1 for the root) and its own box (lo x, y, z, hi x, y, z); per j-cluster
  // the wide node that holds it as a child.
  const std::int32_t* wideParent;
  const double* wideOwnBox;
  const std::int32_t* wideLeafParent;
};


// What Kernels::nearest gives for particles first … last − 1, each at its offset from first. With
// slot > 0 also the leaves its search scanned, with the least d² in each (slot entries per particle from
// leaf and least; leaves says how many, slot + 1 where there were more), and cut: every particle with a
// d² below it lies in a leaf scanned.
struct KnnOut {
  double* inner2;
  double* outer2;
  double* cut;
  std::size_t slot;
  std::uint32_t* leaf;
  double* least;
  std::uint32_t* leaves;
};

struct Kernels {
  const char* name;
  // The j-clusters in the ranges whose box lies nearer than √r2 to the box [lo, hi], appended to out in
  // order; returns how many. out needs room for every j-cluster of the ranges plus kJ.
  std::size_t (*boxFilter)(const BoxArrays& b, const double lo[3], const double hi[3], double r2,
                           const std::uint32_t* ranges, std::size_t nRanges, std::uint32_t* out);
  // Σ_j m_j f(r_ij/h_i) (self included) and the count of j with d² < s2_i (self included), for the kI
  // particles of i-cluster c over the j-clusters js[0 … nj), f of eq. (2) or of the table's kernel.
  void (*density)(const Arrays& p, std::size_t c, const std::uint32_t* js, std::size_t nj, double sum[kI],
                  double count[kI]);
  // Σ_j m_j (A_i + A_j) g(r_ij/h_i) (x_i − x_j), g(v) = f'(v)/v, for the kI particles of i-cluster c.
  void (*force)(const Arrays& p, std::size_t c, const std::uint32_t* js, std::size_t nj, double out[kI][3]);
  // The symmetric forms for one h shared by all (ih and s2 the same on every real lane): each pair i < j
  // (in curve order) counted once, from i's list, which holds only j-clusters at or after i's own. The
  // i-side sums are returned as above (without the self term); j's share is added into jRho and jCount
  // (density) or jx, jy, jz (force: −m_i (A_i + A_j) g (x_i − x_j)).
  void (*densitySym)(const Arrays& p, std::size_t c, const std::uint32_t* js, std::size_t nj, double* jRho,
                     double* jCount, double sum[kI], double count[kI]);
  void (*forceSym)(const Arrays& p, std::size_t c, const std::uint32_t* js, std::size_t nj, double* jx, double* jy,
                   double* jz, double out[kI][3]);
  // S = Σ_j m_j f(v) and D = Σ_j m_j v f'(v) (dS/dh = −D/h) over the j-clusters js for the kI particles
  // of i-cluster c, each at its own ih and s2 (the η rule's Newton steps, in lockstep).
  void (*etaSums)(const Arrays& p, std::size_t c, const std::uint32_t* js, std::size_t nj, double S[kI], double D[kI]);
  // The j-clusters among cand[0 … n) with at least one pair d² < s²_i for a particle i of i-cluster c,
  // written to out in order; returns how many.
  std::size_t (*prune)(const Arrays& p, std::size_t c, const std::uint32_t* cand, std::size_t n, std::uint32_t* out);
  // Appends to out every d² < cut from (xi, yi, zi) to the lanes of the j-clusters js; returns how many.
  // out needs room for every lane of them plus kJ.
  std::size_t (*keepBelow)(const Arrays& p, double xi, double yi, double zi, const std::uint32_t* js, std::size_t nj,
                           double cut, double* out);
  // The sums of etaSums for one particle at (xi, yi, zi) with 1/h = ih and (2h)² = s2, over the j-clusters
  // js (a particle that finishes on its own, without the cost of three idle lanes).
  void (*kernelSums)(const Arrays& p, double xi, double yi, double zi, double ih, double s2, const std::uint32_t* js,
                     std::size_t nj, double& S, double& D);
  // For each particle i in [first, last) (curve order): the K smallest d² from it over all particles,
  // itself included, exactly; out.inner2 gets the (K−1)-th and out.outer2 the K-th (both +∞ where fewer
  // than K are finite). scratch holds 3 (2K + 3kJ) doubles.
  void (*nearest)(const Arrays& p, const KnnTree& t, std::size_t first, std::size_t last, std::size_t K,
                  double* scratch, const KnnOut& out);
  // The ranges [lo, hi) of j-cluster indices (pairs of entries written to out, in curve order, adjacent
  // ranges merged; returns how many entries) that hold every particle nearer than √r2 to the box
  // [lo, hi]: a superset, at the granularity of whole j-clusters and of whole subtrees that lie within
  // reach, from a walk of the 8-wide tree testing a node's 8 children at once. Only j-clusters ≥ from.
  // out needs room for two entries per j-cluster.
  std::size_t (*rangesNear)(const KnnTree& t, const double lo[3], const double hi[3], double r2, std::uint32_t from,
                            std::uint32_t* out);
};

// The widest set this CPU runs, unless SPHX_ISA (avx512, avx2, sse2) asks for a narrower one, for the
// smoothing kernel `kernel` (a KernelKind's value; 0 is M4). Throws std::runtime_error for an unknown
// SPHX_ISA or one the CPU (or the build) lacks.
const Kernels& kernels(int kernel = 0);

namespace avx512 {
const Kernels* table(int kernel);  // null when the build has no AVX-512 unit
}
namespace avx2 {
const Kernels* table(int kernel);
}
namespace sse2 {
const Kernels* table(int kernel);
}

}  // namespace sphx::cluster
