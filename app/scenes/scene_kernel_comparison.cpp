// New (issue 14): the six kernels side by side on one sample and one set of shell probes. Per kernel:
// (a) the least E_r each probe reaches over every h and (b) the N_n (% of N) where it does, per shell:
// the median over the shell's probes, the quartiles and the extremes; (c) E_r against N_n for one probe
// (the one under the mouse in the explorer; headless, the first probe of the middle shell), its optimum
// marked; (d) the median E_r at the shell probes of fixed-count single kernels at N_n = 16 … 512 against
// their cost (run time, or kernel-pair evaluations for reproducible pictures). E_r against N_n, not h:
// the kernels' supports (2h, 2.5h, 3h) differ, their neighbour counts compare directly.
#include <algorithm>
#include <cmath>
#include <string>

#include "scene_common.hpp"
#include "scenes_all.hpp"
#include "sphx/stats.hpp"

namespace sphx::scenes {

namespace {

struct KernelLook {
  Colour colour;
  Dash dash;
  std::string label;  // "M5 quartic (2.5h)": the name and the support ζh
};

// The support ζ as the legend and the footnote write it: "2h", "2.5h".
std::string supportText(KernelKind k) { return fixed(kernelConstants(k).support, 3) + "h"; }

// B-splines solid in warm colours, Wendland kernels dashed in cool ones: told apart without colour too.
KernelLook lookOf(KernelKind k) {
  const auto look = [k](Colour c, Dash d, const char* name) {
    return KernelLook{c, d, std::string(name) + " (" + supportText(k) + ")"};
  };
  switch (k) {
    case KernelKind::M4: return look(Colour::Black, Dash::Solid, "M4 cubic");
    case KernelKind::M5: return look(Colour::Orange, Dash::Solid, "M5 quartic");
    case KernelKind::M6: return look(Colour::Vermillion, Dash::Solid, "M6 quintic");
    case KernelKind::WendlandC2: return look(Colour::SkyBlue, Dash::Dashed, "Wendland C2");
    case KernelKind::WendlandC4: return look(Colour::Blue, Dash::Dashed, "Wendland C4");
    case KernelKind::WendlandC6: return look(Colour::Green, Dash::Dashed, "Wendland C6");
  }
  return {Colour::Grey, Dash::Dotted, "?"};
}

// The fixed-count single kernels of panel (d): powers of two, at most N − 2 (every other particle but one).
std::vector<std::size_t> fixedCounts(std::size_t n) {
  std::vector<std::size_t> out;
  for (std::size_t c = 16; c <= 512; c *= 2) {
    const std::size_t clamped = std::min(c, n - 2);
    if (out.empty() || out.back() != clamped) out.push_back(clamped);
  }
  return out;
}

// The kernels in the order of Needs::studies: the explorer's own kernel first (its study gives the probe
// panel its E(h) curves), then the others in kKernelKinds' order.
std::vector<KernelKind> studyOrder(KernelKind first) {
  std::vector<KernelKind> out{first};
  for (const KernelKind k : kKernelKinds)
    if (k != first) out.push_back(k);
  return out;
}

const StudyResult& studyOf(const Results& res, KernelKind k) {
  for (const StudyResult& r : res.studies)
    if (r.params.kernel == k) return r;
  throw std::logic_error("kernel-comparison: no study of " + kernelName(k));
}

// Where kernel k's bar stands in the group of shell s (panels (a) and (b)), and where the shell's probes
// lie for the mouse: spread over the group in order of radius.
double barX(std::size_t s, std::size_t k) { return static_cast<double>(s) + (static_cast<double>(k) - 2.5) * 0.13; }
double probeX(std::size_t s, std::size_t rank, std::size_t count) {
  return static_cast<double>(s) - 0.38 + 0.76 * (static_cast<double>(rank) + 0.5) / static_cast<double>(count);
}

// (c)'s top: an estimate 10 times as far off as the exact field is long has no digit right, and above it
// the curves would only squeeze the minima into the bottom of the panel.
constexpr double kTop = 10.0;

// The median, quartiles and extremes of a shell's values: one kernel's bar.
struct Spread {
  double lo, q1, med, q3, hi;
};
Spread spreadOf(const std::vector<double>& v) {
  return {quantile(v, 0.0), quantile(v, 0.25), quantile(v, 0.5), quantile(v, 0.75), quantile(v, 1.0)};
}

// Columns of the table: text record, kernel; numbers below (NaN where a record has no such value).
const std::vector<std::string> kColumns = {"shell", "id", "r_over_rc", "h", "n_ngb", "n_ngb_percent", "e_r",
                                           "flags", "e_r_q1", "e_r_q3", "e_r_min", "e_r_max", "n_ngb_percent_q1",
                                           "n_ngb_percent_q3", "n_ngb_percent_min", "n_ngb_percent_max", "pairs",
                                           "median_s", "min_s"};
std::vector<double> row() { return std::vector<double>(kColumns.size(), std::nan("")); }
std::size_t col(const char* name) {
  return static_cast<std::size_t>(std::find(kColumns.begin(), kColumns.end(), name) - kColumns.begin());
}

class KernelComparison final : public Scene {
 public:
  std::string name() const override { return "kernel-comparison"; }
  std::string description() const override {
    return "Six kernels on one sample: least E_r and its N_n per shell, E_r against N_n, error against cost";
  }
  Needs needs(const SceneParams& p) const override {
    Needs n;
    for (const KernelKind k : studyOrder(p.kernel)) {
      StudyNeed s;
      s.params = shellStudy(p);
      s.params.kernel = k;
      s.depth = Depth::Optima;
      n.studies.push_back(s);
    }
    for (const KernelKind k : kKernelKinds)
      for (const std::size_t c : fixedCounts(p.n)) {
        FieldNeed f;
        f.neighbourPercent = percentOf(static_cast<double>(c), p.n);
        f.ratio = 1.0;
        f.kernel = k;
        n.fields.push_back(f);
      }
    n.repeat = p.costInPairs ? 1 : p.repeat;
    return n;
  }

  void build(const SceneParams& p, const Results& res, Rendered& out) const override {
    Figure& fig = out.figure;
    const StudyResult& own = res.studies.front();
    fig.title = "Six kernels on one sample: the least force error, where it lies, and what it costs";
    fig.rows = 2;
    fig.cols = 2;
    out.table.textColumns = {"record", "kernel"};
    out.table.columns = kColumns;
    // The probes as the explorer lists them: the middle shell first (its first probe is (c)'s until the
    // mouse picks another), then the inner and the outer shell, each in order of radius.
    std::vector<std::size_t> order, shellOf, rankOf, countOf;
    for (const std::size_t s : {1U, 0U, 2U}) {
      const std::vector<std::size_t> qs = shellByRadius(own, s);
      for (std::size_t i = 0; i < qs.size(); ++i) {
        order.push_back(qs[i]);
        shellOf.push_back(s);
        rankOf.push_back(i);
        countOf.push_back(qs.size());
      }
    }
    const auto& shells = std::get<ShellProbes>(own.params.probes).shells;
    for (std::size_t i = 0; i < order.size(); ++i) {
      const Optimum& o = own.optima[order[i]].byEr;
      out.probes.push_back(probeInfo(own, order[i], p.rc, shellLabel(shells[shellOf[i]]), o.h, o.nNgb, o.errors));
      for (const int panel : {0, 1})
        out.anchors.push_back(Anchor{panel, probeX(shellOf[i], rankOf[i], countOf[i]), i});
    }
    Panel a = shellPanel("(a) least E_r over h, per shell", "min over h of E_r");
    Panel b = shellPanel("(b) N_n at that optimum", "N_n at the optimum (% of N)");
    b.col = 1;
    Panel c, d;
    c.row = d.row = 1;
    d.col = 1;
    c.x.label = "N_n (neighbours within the support)";
    c.y.label = "E_r (at most 10 drawn)";
    d.y.label = "E_r";
    c.x.log = c.y.log = d.x.log = d.y.log = true;
    c.x.range = std::array<double, 2>{1.0, static_cast<double>(p.n)};
    c.legend = true;
    c.legendCorner = Corner::TopRight;  // above every curve: at large N_n E_r tends to 1 from below
    d.title = "(d) fixed-count SPH: median E_r and its cost";
    d.x.label = p.costInPairs ? "kernel-pair evaluations per whole field (N · N_n, any kernel)"
                              : "run time of the whole field (s), least of " + std::to_string(p.repeat) + " runs";
    LinkedPanel la{0, 0, {}, std::vector<std::vector<Series>>(order.size())};
    LinkedPanel lb = la, lc = la;
    lb.panel = 1;
    lc.panel = 2;
    std::size_t next = 0;
    for (std::size_t k = 0; k < kKernelKinds.size(); ++k) {
      const KernelKind kernel = kKernelKinds[k];
      const KernelLook look = lookOf(kernel);
      const StudyResult& r = studyOf(res, kernel);
      addBars(a, b, out.table, p, r, k);
      for (std::size_t i = 0; i < order.size(); ++i) {
        const Optimum& o = r.optima[order[i]].byEr;
        for (auto [l, y] : {std::pair{&la, o.errors.eR}, std::pair{&lb, percentOf(o.nNgb, p.n)}}) {
          if (k == 0) l->byProbe[i].push_back(Series{"the probe of (c)", Series::Kind::Points, {}, {}, Colour::Purple,
                                                     Dash::Solid, 8.0F});
          l->byProbe[i].front().x.push_back(barX(shellOf[i], k));
          l->byProbe[i].front().y.push_back(y);
        }
        lc.byProbe[i].push_back(curve(r, order[i], look));
        lc.byProbe[i].push_back(optimumMark(o, look.colour));
        if (i == 0) addCurveRows(out.table, p, r, order[i]);
      }
      addCost(d, out.table, p, res, next, kernel);
    }
    for (const std::size_t q : order) lc.titles.push_back(curveTitle(p, own, q));
    la.keep = a.series.size();
    lb.keep = b.series.size();
    fig.panels = {std::move(a), std::move(b), std::move(c), std::move(d)};
    out.linked = {std::move(la), std::move(lb), std::move(lc)};
    linkProbe(out, 0);
    fig.footnote = "Plummer sphere, N = " + std::to_string(p.n) + ", r_c = " + fixed(p.rc, 4) + ", γ = " +
                   gammaText(p.gamma) + ", seed " + std::to_string(p.seed) +
                   "; kernels M4, M5, M6 (B-splines, support " + supportText(KernelKind::M4) + ", " +
                   supportText(KernelKind::M5) + ", " + supportText(KernelKind::M6) + ") and Wendland C2, C4, C6 (" +
                   supportText(KernelKind::WendlandC2) + "); " +
                   std::to_string(own.probes.ids.size()) +
                   " shell probes. (a), (b): dot = median over a shell's probes, thick bar = quartiles, thin bar "
                   "= min to max, purple = the probe of (c) (in the explorer: the one under the mouse in (a) or (b)). "
                   "(c): dot = least E_r, × = a flagged one. (d): single kernels with N_n = " + countsText(p.n) +
                   " neighbours each, median over the probes";
    if (!p.window.whole())
      fig.footnote += "; optima within N_n = " + fixed(p.window.lo, 4) + "–" + fixed(p.window.hi, 4) + " % of N";
  }

 private:
  static std::string countsText(std::size_t n) {
    std::string s;
    for (const std::size_t c : fixedCounts(n)) s += (s.empty() ? "" : ", ") + std::to_string(c);
    return s;
  }

  static Panel shellPanel(const std::string& title, const std::string& yLabel) {
    Panel p;
    p.title = title;
    p.x.label = "shell r/r_c";
    p.x.range = std::array<double, 2>{-0.5, 2.5};
    p.x.ticks = {0.0, 1.0, 2.0};
    p.y.label = yLabel;
    p.y.log = true;
    return p;
  }

  // Kernel k's three bars (one per shell) in (a) and (b), and their rows of the table.
  static void addBars(Panel& a, Panel& b, DataTable& table, const SceneParams& p, const StudyResult& r,
                      std::size_t k) {
    const KernelKind kernel = kKernelKinds[k];
    const KernelLook look = lookOf(kernel);
    const auto& shells = std::get<ShellProbes>(r.params.probes).shells;
    // Per shell, the spread of the least E_r and of N_n (% of N) at it, over the shell's probes.
    std::vector<std::pair<Spread, Spread>> spreads;
    for (std::size_t s = 0; s < shells.size(); ++s) {
      std::vector<double> er, nn;
      for (const std::size_t q : shellByRadius(r, s)) {
        er.push_back(r.optima[q].byEr.errors.eR);
        nn.push_back(percentOf(r.optima[q].byEr.nNgb, p.n));
      }
      spreads.emplace_back(spreadOf(er), spreadOf(nn));
    }
    for (Panel* panel : {&a, &b}) {
      const bool er = panel == &a;
      Series thin{"", Series::Kind::Segments, {}, {}, look.colour, Dash::Solid, 1.5F};
      Series thick{"", Series::Kind::Segments, {}, {}, look.colour, Dash::Solid, 6.0F};
      Series dots{er ? look.label : "", Series::Kind::Points, {}, {}, look.colour, Dash::Solid, 11.0F};
      for (std::size_t s = 0; s < shells.size(); ++s) {
        const Spread& sp = er ? spreads[s].first : spreads[s].second;
        const double x = barX(s, k);
        thin.x.insert(thin.x.end(), {x, x});
        thin.y.insert(thin.y.end(), {sp.lo, sp.hi});
        thick.x.insert(thick.x.end(), {x, x});
        thick.y.insert(thick.y.end(), {sp.q1, sp.q3});
        dots.x.push_back(x);
        dots.y.push_back(sp.med);
        if (!er) continue;
        const Spread& sn = spreads[s].second;
        std::vector<double> v0 = row();
        v0[col("shell")] = shells[s];
        for (const auto& [name, value] :
             {std::pair{"e_r", sp.med}, {"e_r_q1", sp.q1}, {"e_r_q3", sp.q3}, {"e_r_min", sp.lo}, {"e_r_max", sp.hi},
              {"n_ngb_percent", sn.med}, {"n_ngb_percent_q1", sn.q1}, {"n_ngb_percent_q3", sn.q3},
              {"n_ngb_percent_min", sn.lo}, {"n_ngb_percent_max", sn.hi}})
          v0[col(name)] = value;
        table.add({"shell", kernelName(kernel)}, v0);
      }
      panel->series.insert(panel->series.end(), {std::move(thin), std::move(thick), std::move(dots)});
    }
    for (std::size_t q = 0; q < r.optima.size(); ++q) {
      const Optimum& o = r.optima[q].byEr;
      std::vector<double> v = row();
      v[col("shell")] = shells[static_cast<std::size_t>(r.probes.shell[q])];
      v[col("id")] = static_cast<double>(r.probes.ids[q]);
      v[col("r_over_rc")] = r.radius[q] / p.rc;
      v[col("h")] = o.h;
      v[col("n_ngb")] = o.nNgb;
      v[col("n_ngb_percent")] = percentOf(o.nNgb, p.n);
      v[col("e_r")] = o.errors.eR;
      v[col("flags")] = o.flags;
      table.add({"optimum", kernelName(kernel)}, v);
    }
  }

  // E_r against N_n on the sweep's grid (N_n = 0, below the first neighbour, has no place on a log axis).
  static Series curve(const StudyResult& r, std::size_t q, const KernelLook& look) {
    Series s{look.label, Series::Kind::Line, {}, {}, look.colour, look.dash, 2.0F};
    const ErrorCurve& c = r.curves[q].curve;
    for (std::size_t k = 0; k < c.computed; ++k)
      if (c.nNgb[k] > 0) {
        s.x.push_back(c.nNgb[k]);
        s.y.push_back(std::min(c.eR[k], kTop));
      }
    return s;
  }

  static Series optimumMark(const Optimum& o, Colour colour) {
    const bool flagged = (o.flags & kMarkedOptimum) != 0U;
    return Series{"", Series::Kind::Points, {static_cast<double>(o.nNgb)}, {o.errors.eR}, colour, Dash::Solid,
                  flagged ? 13.0F : 10.0F, flagged ? Marker::Cross : Marker::Circle};
  }

  static std::string curveTitle(const SceneParams& p, const StudyResult& r, std::size_t q) {
    return "(c) E_r against N_n: probe " + std::to_string(r.probes.ids[q]) + ", r/r_c = " + fixed(r.radius[q] / p.rc, 3);
  }

  static void addCurveRows(DataTable& table, const SceneParams& p, const StudyResult& r, std::size_t q) {
    const ErrorCurve& c = r.curves[q].curve;
    for (std::size_t k = 0; k < c.computed; ++k) {
      std::vector<double> v = row();
      v[col("id")] = static_cast<double>(r.probes.ids[q]);
      v[col("r_over_rc")] = r.radius[q] / p.rc;
      v[col("h")] = r.h[k];
      v[col("n_ngb")] = c.nNgb[k];
      v[col("n_ngb_percent")] = percentOf(c.nNgb[k], p.n);
      v[col("e_r")] = c.eR[k];
      table.add({"curve", kernelName(r.params.kernel)}, v);
    }
  }

  // Kernel `kernel`'s fixed-count runs (res.fields from `next` on) in (d), and their rows of the table.
  static void addCost(Panel& d, DataTable& table, const SceneParams& p, const Results& res, std::size_t& next,
                      KernelKind kernel) {
    const KernelLook look = lookOf(kernel);
    Series line{"", Series::Kind::Line, {}, {}, look.colour, look.dash, 2.0F};
    for (const std::size_t count : fixedCounts(p.n)) {
      const FieldResult& f = res.fields.at(next++);
      std::vector<double> e;
      for (const ErrorTerms& t : f.probeErrors) e.push_back(t.eR);
      const Spread sp = spreadOf(e);
      // The least time of the repeats: what the run costs, least disturbed by whatever else the machine runs.
      line.x.push_back(p.costInPairs ? static_cast<double>(f.pairs) : f.minS);
      line.y.push_back(sp.med);
      std::vector<double> v = row();
      v[col("n_ngb")] = static_cast<double>(count);
      v[col("n_ngb_percent")] = percentOf(static_cast<double>(count), p.n);
      for (const auto& [name, value] : {std::pair{"e_r", sp.med}, {"e_r_q1", sp.q1}, {"e_r_q3", sp.q3},
                                        {"e_r_min", sp.lo}, {"e_r_max", sp.hi}, {"median_s", f.medianS},
                                        {"min_s", f.minS}, {"pairs", static_cast<double>(f.pairs)}})
        v[col(name)] = value;
      table.add({"fixed_count", kernelName(kernel)}, v);
    }
    Series dots{"", Series::Kind::Points, line.x, line.y, look.colour, Dash::Solid, 8.0F};
    d.series.insert(d.series.end(), {std::move(line), std::move(dots)});
  }
};

}  // namespace

std::unique_ptr<Scene> makeKernelComparisonScene() { return std::make_unique<KernelComparison>(); }

}  // namespace sphx::scenes
