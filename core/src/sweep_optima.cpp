// The optima of each probe's curve (README "The global optimum"): the global minimum of E_r, every
// crossing |a| = |e| (where E_mod = 0), and the E_mod-optimal h chosen among them, over every h > 0 and
// within a window of neighbour counts.
//
// The curves run from below the first neighbour until the tail bound proves that no larger h gives a lower
// E_r (computeCurves), so a minimum over the evaluated range is a minimum over every h > 0. Between grid
// values the field is smooth except at events (a neighbour entering the support at r = ζh, or crossing
// one of the kernel's piece boundaries at r = βh). Where many neighbours make events dense, one term changes the sum
// little and the field is smooth on the scale of a cell: a cubic model of a(h) through the nodes says
// which cells could hold a value below the lowest found, and only those are refined. Where few neighbours
// make events sparse, one term can swing the sum within a fraction of a cell: every interval between
// events is sampled, and every local minimum among the samples refined.
#include <algorithm>
#include <charconv>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <boost/math/tools/minima.hpp>
#include <boost/math/tools/roots.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "sphx/sweep.hpp"
#include "sweep_internal.hpp"

namespace sphx {

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
// A cell whose upper end has at most this many neighbours has no more events than the grid has values
// near it (N_n grows as h³: about 0.1·N_n entries per cell at 26 values per doubling).
constexpr std::uint32_t kSparseNeighbours = 24;
constexpr int kSubSamples = 3;    // samples inside each interval between events of a sparse cell
constexpr int kModelPoints = 8;   // a dense cell's model is read at kModelPoints − 1 inner points
constexpr int kBrentBits = 26;    // Brent's tolerance: 2^(1−bits) relative in h
constexpr int kRootBits = 40;     // the crossings' tolerance
// A dense cell is refined when its model comes within this factor of the lowest value found so far.
constexpr double kCandidateFactor = 1.5;

enum class Objective { Er, Emod };

struct Sample {
  double h;
  Vec3 a;
  bool sparse;  // inside a sparse cell or at its ends
};

struct CellModel {
  bool dense = false;
  double predEr = kInf, predEmod = kInf;  // the model's lowest inner values
  double crossT = -1.0;  // where the model's σ is most opposite to the sign of both nodes (−1: no such point)
};

class ProbeSearch {
 public:
  ProbeSearch(const SweepContext& c, std::size_t p, const ProbeCurves& pc, detail::CellTerms (&cells)[2])
      : m_pc(pc), m_nb(c.geometry.probes[p]), m_grid(c.geometry.grid), m_fieldAt(c, p, cells),
        m_ne(pc.exact.norm()), m_n(pc.curve.computed), m_zeta(kernelConstants(c.geometry.kernel).support),
        m_breaks(kernelBreaks(c.geometry.kernel)) {
    buildSamples();
    buildModels();
  }

  // Lowest value of the objective over [lo, hi] (inside the evaluated range): its h.
  double minimise(Objective obj, double lo, double hi) {
    std::vector<Sample> s;
    s.reserve(m_samples.size() + 2);
    const auto add = [&](double h) { s.push_back({h, eval(h), false}); };
    if (!(lo == m_samples.front().h)) add(lo);
    for (const Sample& x : m_samples)
      if (x.h >= lo && x.h <= hi && !(s.size() > 0 && s.back().h == x.h)) s.push_back(x);
    if (s.back().h < hi) add(hi);
    std::vector<double> v(s.size());
    std::size_t best = s.size();  // the lowest finite value (NaN compares false)
    for (std::size_t i = 0; i < s.size(); ++i) {
      v[i] = value(obj, s[i].a);
      if (!std::isnan(v[i]) && (best == s.size() || v[i] < v[best])) best = i;
    }
    if (best == s.size()) return kNan;
    double bestH = s[best].h, bestV = v[best];
    // The field at bestH, kept for the optimum's own evaluation (evalKept): eval's, which for a sample that
    // rounds onto a grid value is that node's stored field, not the sample's own sum.
    Vec3 bestA = eval(bestH);
    struct Candidate {
      double a, b, prio;
      bool always;
    };
    std::vector<Candidate> cand;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const bool leftOk = i == 0 || v[i] < v[i - 1];  // a plateau (no neighbour: E = 1) counts once
      const bool rightOk = i + 1 == s.size() || v[i] <= v[i + 1];
      if (leftOk && rightOk && std::isfinite(v[i]))
        cand.push_back({s[i == 0 ? 0 : i - 1].h, s[i + 1 == s.size() ? i : i + 1].h, v[i], s[i].sparse});
    }
    for (std::size_t k = 0; k + 1 < m_n; ++k) {
      const CellModel& m = m_models[k];
      const double a = std::max(lo, m_grid.h(k)), b = std::min(hi, m_grid.h(k + 1));
      if (!m.dense || !(a < b)) continue;
      const double pred = obj == Objective::Er ? m.predEr : m.predEmod;
      const double nodes = std::min(value(obj, m_pc.curve.field[k]), value(obj, m_pc.curve.field[k + 1]));
      if (pred < nodes) cand.push_back({a, b, pred, false});
    }
    std::sort(cand.begin(), cand.end(), [](const Candidate& x, const Candidate& y) { return x.prio < y.prio; });
    for (const Candidate& k : cand) {
      if (!k.always && k.prio > kCandidateFactor * bestV) continue;
      if (!(k.a < k.b)) continue;
      double runU = kNan, runE = kInf;  // the lowest value this run has seen, and its field
      Vec3 runA;
      const auto f = [&](double u) {
        const Vec3 a = eval(u * k.a);
        const double e = value(obj, a);
        if (e < runE) {
          runU = u;
          runE = e;
          runA = a;
        }
        return std::isnan(e) ? kInf : e;
      };
      const auto [u, e] = boost::math::tools::brent_find_minima(f, 1.0, k.b / k.a, kBrentBits);
      if (e < bestV) {
        bestV = e;
        bestH = std::clamp(u * k.a, k.a, k.b);
        bestA = u == runU && bestH == u * k.a ? runA : eval(bestH);
      }
    }
    m_kept.emplace_back(bestH, bestA);
    return bestH;
  }

  // Every h where |a| = |e| over the evaluated range, by increasing h.
  std::vector<double> crossings() {
    struct Bracket {
      double a, b, fa, fb;
    };
    std::vector<Bracket> brackets;
    std::vector<double> roots;
    const auto sigma = [&](const Vec3& a) { return (m_ne - a.norm()) / m_ne; };
    for (std::size_t i = 0; i + 1 < m_samples.size(); ++i) {
      const double s0 = sigma(m_samples[i].a), s1 = sigma(m_samples[i + 1].a);
      if (s0 == 0.0) roots.push_back(m_samples[i].h);
      if (s0 * s1 < 0.0) brackets.push_back({m_samples[i].h, m_samples[i + 1].h, s0, s1});
    }
    // A dense cell whose model dips through |e| and back between two nodes of one sign: split it there.
    for (std::size_t k = 0; k + 1 < m_n; ++k) {
      const CellModel& m = m_models[k];
      if (!m.dense || m.crossT < 0.0) continue;
      const double hm = m_grid.h(k) * std::exp2(m.crossT / m_grid.perOctave());
      const double sk = sigma(m_pc.curve.field[k]), sm = sigma(eval(hm)), sk1 = sigma(m_pc.curve.field[k + 1]);
      if (sk * sm < 0.0) {
        brackets.push_back({m_grid.h(k), hm, sk, sm});
        brackets.push_back({hm, m_grid.h(k + 1), sm, sk1});
      }
    }
    for (const Bracket& br : brackets) {
      const auto f = [&](double h) { return sigma(eval(h)); };
      std::uintmax_t iterations = 80;
      const auto [r0, r1] = boost::math::tools::toms748_solve(
          f, br.a, br.b, br.fa, br.fb, boost::math::tools::eps_tolerance<double>(kRootBits), iterations);
      const Vec3 a0 = eval(r0), a1 = eval(r1);
      const bool first = std::fabs(sigma(a0)) <= std::fabs(sigma(a1));
      roots.push_back(first ? r0 : r1);
      m_kept.emplace_back(roots.back(), first ? a0 : a1);  // asked again by evalKept while its cell is held
    }
    std::sort(roots.begin(), roots.end());
    roots.erase(std::unique(roots.begin(), roots.end()), roots.end());
    return roots;
  }

  // The field at h: the stored node on a grid value, the interpolated field between.
  Vec3 eval(double h) {
    if (h >= m_grid.h(m_n - 1)) return m_pc.curve.field[m_n - 1];
    const std::size_t k = m_grid.cellOf(h);
    if (k != HGrid::npos && k < m_n && m_grid.h(k) == h) return m_pc.curve.field[k];
    return m_fieldAt(h);
  }

  // eval(h), or the value kept for h by the crossings and the minima (and by an earlier evalKept): the
  // optimum at a crossing or a minimum asks for its field again when that cell's terms are no longer held,
  // and they would be gathered again (a third of the search's gathers before, 40 % of its P/ρ² reads).
  Vec3 evalKept(double h) {
    for (const auto& [x, a] : m_kept)
      if (x == h) return a;
    m_kept.emplace_back(h, eval(h));
    return m_kept.back().second;
  }

  double low() const { return m_grid.h(0); }
  double high() const { return m_grid.h(m_n - 1); }

 private:
  double value(Objective obj, const Vec3& a) const {
    if (!a.allFinite()) return kNan;
    return obj == Objective::Er ? (m_pc.exact - a).norm() / m_ne : std::fabs(m_ne - a.norm()) / m_ne;
  }

  bool sparseCell(std::size_t k) const { return k + 1 < m_n && m_nb.inside[k + 1] <= kSparseNeighbours; }

  void buildSamples() {
    std::vector<double> events;
    for (std::size_t k = 0; k < m_n; ++k) {
      m_samples.push_back({m_grid.h(k), m_pc.curve.field[k], sparseCell(k) || (k > 0 && sparseCell(k - 1))});
      if (!sparseCell(k)) continue;
      const double h0 = m_grid.h(k), h1 = m_grid.h(k + 1);
      events.clear();
      events.push_back(h0);
      for (std::size_t q = m_nb.inside[k]; q < m_nb.inside[k + 1]; ++q) events.push_back(m_nb.r[q] / m_zeta);  // r = ζh
      for (const double beta : m_breaks) {  // r = βh
        const auto from = std::lower_bound(m_nb.r.begin(), m_nb.r.end(), beta * h0);
        const auto to = std::lower_bound(from, m_nb.r.end(), beta * h1);
        for (auto q = from; q != to; ++q) events.push_back(*q / beta);
      }
      events.push_back(h1);
      std::sort(events.begin(), events.end());
      for (std::size_t e = 0; e + 1 < events.size(); ++e) {
        const double a = std::max(events[e], h0), b = std::min(events[e + 1], h1);
        if (!(a < b)) continue;
        if (a > h0) m_samples.push_back({a, m_fieldAt(a), true});
        for (int i = 1; i <= kSubSamples; ++i) {
          const double h = a * std::pow(b / a, static_cast<double>(i) / (kSubSamples + 1));
          m_samples.push_back({h, m_fieldAt(h), true});
        }
      }
    }
    // In h order already: node k, then its cell's events and samples (all in (h_k, h_{k+1})), then node k+1.
  }

  // Cubic Hermite model of a(t) over each dense cell, t in cell units, slopes by central differences.
  void buildModels() {
    m_models.assign(m_n, CellModel{});
    const std::vector<Vec3>& f = m_pc.curve.field;
    const auto slope = [&](std::size_t k) -> Vec3 {
      if (k > 0 && k + 1 < m_n) return 0.5 * (f[k + 1] - f[k - 1]);
      return k + 1 < m_n ? Vec3(f[k + 1] - f[k]) : Vec3(f[k] - f[k - 1]);
    };
    for (std::size_t k = 0; k + 1 < m_n; ++k) {
      if (sparseCell(k) || !f[k].allFinite() || !f[k + 1].allFinite()) continue;
      CellModel& m = m_models[k];
      m.dense = true;
      const Vec3 d0 = slope(k), d1 = slope(k + 1);
      const double s0 = m_ne - f[k].norm(), s1 = m_ne - f[k + 1].norm();
      const double sign = s0 > 0.0 && s1 > 0.0 ? 1.0 : s0 < 0.0 && s1 < 0.0 ? -1.0 : 0.0;
      double mostOpposite = 0.0;
      for (int i = 1; i < kModelPoints; ++i) {
        const double t = static_cast<double>(i) / kModelPoints, t2 = t * t, t3 = t2 * t;
        const Vec3 a = (2 * t3 - 3 * t2 + 1) * f[k] + (t3 - 2 * t2 + t) * d0 + (-2 * t3 + 3 * t2) * f[k + 1] + (t3 - t2) * d1;
        m.predEr = std::min(m.predEr, (m_pc.exact - a).norm() / m_ne);
        const double s = (m_ne - a.norm()) / m_ne;
        m.predEmod = std::min(m.predEmod, std::fabs(s));
        if (sign * s < mostOpposite) {
          mostOpposite = sign * s;
          m.crossT = t;
        }
      }
    }
  }

  const ProbeCurves& m_pc;
  const ProbeNeighbourhood& m_nb;
  const HGrid& m_grid;
  detail::ProbeFieldAt m_fieldAt;
  double m_ne;
  std::size_t m_n;
  double m_zeta;
  std::vector<double> m_breaks;
  std::vector<Sample> m_samples;
  std::vector<CellModel> m_models;
  std::vector<std::pair<double, Vec3>> m_kept;  // evalKept's values
};

Optimum undefinedOptimum(const ProbeCurves& pc) {
  Optimum o;
  o.errors = ErrorTerms{kNan, kNan, kNan, kNan, pc.exact.norm() == 0.0 ? kExactZero : kNonFinite};
  o.flags = kOptimumUndefined | o.errors.flags;
  return o;
}

// The optimum at h with its errors, neighbours and flags.
Optimum optimumAt(ProbeSearch& search, const SweepContext& c, std::size_t p, const ProbeCurves& pc, double h) {
  if (!std::isfinite(h)) return undefinedOptimum(pc);  // nothing defined in the range
  Optimum o;
  o.h = h;
  o.field = search.evalKept(h);
  o.errors = decomposeError(pc.exact, o.field);
  o.nNgb = sweepNeighbours(c.geometry, p, h);
  o.flags = o.errors.flags;
  if (h == search.low()) o.flags |= kOptimumAtLowEdge;
  if (!pc.curve.proven) o.flags |= kOptimumUnproven | (h == search.high() ? kOptimumAtHighEdge : 0U);
  if (o.nNgb <= 2) o.flags |= kOptimumFewNeighbours;
  if (o.nNgb + 1 == c.particles.size()) o.flags |= kOptimumAllInside;
  return o;
}

// The E_mod optimum over [lo, hi]: the crossing there that `choice` picks (relative to the E_r optimum `er`
// of the same range), or the minimum of E_mod where no crossing lies in the range.
Optimum modulusOptimum(ProbeSearch& search, const SweepContext& c, std::size_t p, const ProbeCurves& pc,
                       const std::vector<Crossing>& crossings, ModulusChoice choice, double lo, double hi,
                       const Optimum& er) {
  const Crossing* pick = nullptr;
  for (const Crossing& x : crossings) {
    if (x.h < lo || x.h > hi) continue;
    const bool better = pick == nullptr ||
                        (choice == ModulusChoice::LowestEr && x.eR < pick->eR) ||
                        (choice == ModulusChoice::NearestEr &&
                         std::fabs(std::log(x.h / er.h)) < std::fabs(std::log(pick->h / er.h)));
    if (better) pick = &x;
  }
  return optimumAt(search, c, p, pc, pick != nullptr ? pick->h : search.minimise(Objective::Emod, lo, hi));
}

}  // namespace

NeighbourWindow parseNeighbourWindow(const std::string& text) {
  const auto colon = text.find(':');
  const auto real = [&](std::string_view part, double& v) {
    const auto [end, err] = std::from_chars(part.data(), part.data() + part.size(), v);
    return !part.empty() && err == std::errc() && end == part.data() + part.size() && std::isfinite(v);
  };
  NeighbourWindow w;
  if (colon == std::string::npos || !real(std::string_view(text).substr(0, colon), w.lo) ||
      !real(std::string_view(text).substr(colon + 1), w.hi))
    throw std::invalid_argument("the neighbour window '" + text + "' is not LO:HI (percent of N, e.g. 5:20)");
  if (!(w.lo >= 0.0 && w.lo < w.hi && w.hi <= 100.0))
    throw std::invalid_argument("the neighbour window '" + text + "' must satisfy 0 <= LO < HI <= 100 (percent of N)");
  return w;
}

std::string windowText(const NeighbourWindow& w) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g:%.6g", w.lo, w.hi);
  return buf;
}

namespace {
struct ChoiceText {
  const char* name;
  const char* words;
};
// In the order of the enum.
constexpr std::array<ChoiceText, 3> kChoiceText = {{{"nearest-er", "crossing |a| = |e| nearest the E_r optimum"},
                                                    {"lowest-er", "crossing |a| = |e| with the lowest E_r"},
                                                    {"smallest-h", "first crossing |a| = |e| (smallest h)"}}};
}  // namespace

std::string modulusChoiceName(ModulusChoice c) { return kChoiceText[static_cast<std::size_t>(c)].name; }
std::string modulusChoiceWords(ModulusChoice c) { return kChoiceText[static_cast<std::size_t>(c)].words; }

ModulusChoice parseModulusChoice(const std::string& name) {
  for (const ModulusChoice c : kModulusChoices)
    if (name == modulusChoiceName(c)) return c;
  throw std::invalid_argument("unknown E_mod choice '" + name + "' (nearest-er, lowest-er, smallest-h)");
}

std::vector<ProbeOptima> findOptima(const SweepContext& c, const std::vector<ProbeCurves>& curves,
                                    const OptimumOptions& options, const WorkControl& control) {
  CancelPoll poll(control, "optima", curves.size());
  std::vector<ProbeOptima> out(curves.size());
#pragma omp parallel
  {
  detail::CellTerms cells[2];  // reused by each of this thread's probes
#pragma omp for schedule(dynamic, 1)
  for (std::size_t p = 0; p < curves.size(); ++p) {
    poll.run([&] {
      const ProbeCurves& pc = curves[p];
      ProbeOptima& o = out[p];
      const ErrorCurve& cv = pc.curve;
      const bool defined = pc.exact.norm() > 0.0 && cv.computed > 0 &&
                           std::any_of(cv.eR.begin(), cv.eR.begin() + static_cast<std::ptrdiff_t>(cv.computed),
                                       [](double e) { return !std::isnan(e); });
      if (!defined) {
        o.byEr = o.byEmod = o.globalEr = o.globalEmod = undefinedOptimum(pc);
        return;
      }
      ProbeSearch search(c, p, pc, cells);
      for (const double h : search.crossings()) {
        const ErrorTerms t = decomposeError(pc.exact, search.evalKept(h));
        o.crossings.push_back({h, sweepNeighbours(c.geometry, p, h), t.eR, t.eDir});
      }
      o.globalEr = optimumAt(search, c, p, pc, search.minimise(Objective::Er, search.low(), search.high()));
      o.globalEmod =
          modulusOptimum(search, c, p, pc, o.crossings, options.modulus, search.low(), search.high(), o.globalEr);
      if (options.window.whole()) {
        o.byEr = o.globalEr;
        o.byEmod = o.globalEmod;
        return;
      }
      const HInterval w = windowInterval(c.geometry, p, c.particles.size(), options.window);
      const double lo = std::max(search.low(), w.from), hi = std::min(search.high(), w.to);
      if (!(lo <= hi)) {  // no h evaluated has N_n in the window (it needs more neighbours than exist, or none)
        o.byEr = o.byEmod = undefinedOptimum(pc);
        o.byEr.flags |= kOptimumOutsideWindow;
        o.byEmod.flags |= kOptimumOutsideWindow;
        return;
      }
      // A global optimum inside the window is the window's: no second search (one clipped to the window could
      // settle in another local minimum). The E_mod choice is then relative to the same E_r optimum.
      const bool erInside = w.contains(o.globalEr.h);
      o.byEr = erInside ? o.globalEr : optimumAt(search, c, p, pc, search.minimise(Objective::Er, lo, hi));
      o.byEmod = erInside && w.contains(o.globalEmod.h)
                     ? o.globalEmod
                     : modulusOptimum(search, c, p, pc, o.crossings, options.modulus, lo, hi, o.byEr);
      if (!w.contains(o.globalEr.h)) o.byEr.flags |= kOptimumOutsideWindow;
      if (!w.contains(o.globalEmod.h)) o.byEmod.flags |= kOptimumOutsideWindow;
    });
  }
  }
  poll.finish();
  return out;
}

}  // namespace sphx
