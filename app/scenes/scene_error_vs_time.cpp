// New: the error of a whole-field evaluation at all N particles against its cost, measured. Single
// kernels at several neighbour fractions, the double kernel with k = 2 and k = ∛2 at several h_mod,
// and the per-probe E_r optimum (found by the sweep) as the oracle. The errors are taken at the shell
// probes; the cost is the median run time or, for reproducible pictures, the kernel-pair count.
#include <cmath>

#include "scene_common.hpp"
#include "scenes_all.hpp"
#include "sphx/stats.hpp"

namespace sphx::scenes {

namespace {

struct Family {
  std::string name;
  FieldNeed::Kind kind;
  double ratio;
  std::vector<double> values;  // N_n as % of N (h_mod for the double kernel), or η for Kind::Eta
  Colour colour;
  Dash dash;
};

std::vector<Family> families() {
  return {{"single kernel, N_n = 1 … 40 % of N", FieldNeed::Kind::Single, 1.0, {1, 2, 5, 10, 20, 40}, Colour::Black,
           Dash::Solid},
          {"double kernel, k = 2, N_n(h_mod) = 1 … 10 %", FieldNeed::Kind::Double, 2.0, {1, 2, 5, 10}, Colour::Blue,
           Dash::Dashed},
          {"double kernel, k = ∛2, N_n(h_mod) = 2 … 20 %", FieldNeed::Kind::Double, std::cbrt(2.0), {2, 5, 10, 20},
           Colour::Vermillion, Dash::DashDot},
          {"η rule h = η (m/ρ)^(1/3), η = 1 … 3", FieldNeed::Kind::Eta, 1.0, {1.0, 1.2, 1.6, 2.2, 3.0}, Colour::Purple,
           Dash::Dotted}};
}

// A whole-field run of family f at its i-th value.
FieldNeed fieldNeed(const Family& f, std::size_t i) {
  FieldNeed n{f.kind, f.values[i], f.ratio};
  if (f.kind == FieldNeed::Kind::Eta) {
    n.neighbourPercent = 0.0;
    n.eta = f.values[i];
  }
  return n;
}

std::array<double, 3> spread(const std::vector<double>& v) {
  return {quantile(v, 0.1), quantile(v, 0.5), quantile(v, 0.9)};
}

class ErrorVsTime final : public Scene {
 public:
  std::string name() const override { return "error-vs-time"; }
  std::string description() const override {
    return "Error against measured run time of whole-field evaluations, for every method";
  }
  Needs needs(const SceneParams& p) const override {
    Needs n;
    StudyNeed s;
    s.params = shellStudy(p);
    s.depth = Depth::Optima;
    n.studies.push_back(s);
    for (const Family& f : families())
      for (std::size_t i = 0; i < f.values.size(); ++i) n.fields.push_back(fieldNeed(f, i));
    n.repeat = p.costInPairs ? 1 : p.repeat;
    n.timeOracle = true;
    return n;
  }

  void build(const SceneParams& p, const Results& res, Rendered& out) const override {
    Figure& fig = out.figure;
    DataTable& table = out.table;
    const StudyResult& r = res.studies.front();
    fig.title = "Error of the whole-field ∇P/ρ against its cost";
    fig.rows = 1;
    fig.cols = 2;
    fig.footnote = footnote(p, false) + "; errors over the " + std::to_string(r.probes.ids.size()) +
                   " shell probes (bars: 10th to 90th percentile); " + std::to_string(res.threads) + " threads";
    Panel a, b;
    a.title = "(a) relative error E_r: median";
    b.title = "(b) direction error E_dir: median";
    a.x.label = b.x.label = p.costInPairs ? "kernel-pair evaluations per whole field"
                                          : "run time of the whole field (s), median of " + std::to_string(p.repeat);
    a.y.label = "E_r";
    b.y.label = "E_dir";
    a.x.log = b.x.log = a.y.log = b.y.log = true;
    b.col = 1;
    a.legend = true;
    a.legendCorner = Corner::BottomLeft;
    table.textColumns = {"method"};
    table.columns = {"neighbour_percent", "eta", "ratio", "median_s", "min_s", "pairs", "e_r_median", "e_r_p90",
                     "e_dir_median", "e_dir_p90", "e_mod_median", "e_mod_p90"};
    std::size_t next = 0;
    std::vector<double> perPair;  // run time per kernel pair of every whole-field run
    auto addPoint = [&](Series& line, Series& bars, Series& lineB, Series& barsB, double x,
                        const std::vector<ErrorTerms>& errs, const std::string& method, double pc, double eta,
                        double ratio, double med, double mn, double pairs) {
      std::vector<double> eR, eD, eM;
      for (const ErrorTerms& e : errs) {
        eR.push_back(e.eR);
        eD.push_back(e.eDir);
        eM.push_back(e.eMod);
      }
      const auto sR = spread(eR), sD = spread(eD), sM = spread(eM);
      line.x.push_back(x);
      line.y.push_back(sR[1]);
      bars.x.insert(bars.x.end(), {x, x});
      bars.y.insert(bars.y.end(), {sR[0], sR[2]});
      lineB.x.push_back(x);
      lineB.y.push_back(sD[1]);
      barsB.x.insert(barsB.x.end(), {x, x});
      barsB.y.insert(barsB.y.end(), {sD[0], sD[2]});
      table.add({method}, {pc, eta, ratio, med, mn, pairs, sR[1], sR[2], sD[1], sD[2], sM[1], sM[2]});
    };
    for (const Family& f : families()) {
      Series line{f.name, Series::Kind::Line, {}, {}, f.colour, f.dash, 2.0F};
      Series bars{"", Series::Kind::Segments, {}, {}, f.colour, Dash::Solid, 1.5F};
      Series dots{"", Series::Kind::Points, {}, {}, f.colour, Dash::Solid, 7.0F};
      Series lineB = line, barsB = bars, dotsB = dots;
      for (std::size_t i = 0; i < f.values.size(); ++i, ++next) {
        const FieldResult& fr = res.fields[next];
        const double x = p.costInPairs ? static_cast<double>(fr.pairs) : fr.medianS;
        const bool eta = f.kind == FieldNeed::Kind::Eta;
        addPoint(line, bars, lineB, barsB, x, fr.probeErrors,
                 eta ? "eta" : f.kind == FieldNeed::Kind::Single ? "single" : "double", eta ? std::nan("") : f.values[i],
                 eta ? f.values[i] : std::nan(""), f.ratio, fr.medianS, fr.minS, static_cast<double>(fr.pairs));
        perPair.push_back(fr.medianS / static_cast<double>(fr.pairs));
      }
      dots.x = line.x;
      dots.y = line.y;
      dotsB.x = lineB.x;
      dotsB.y = lineB.y;
      a.series.insert(a.series.end(), {std::move(line), std::move(bars), std::move(dots)});
      b.series.insert(b.series.end(), {std::move(lineB), std::move(barsB), std::move(dotsB)});
    }
    std::vector<ErrorTerms> oracle;
    for (const ProbeOptima& o : r.optima) oracle.push_back(o.byEr.errors);
    Series line{"per-probe E_r optimum (oracle, by sweep)", Series::Kind::Points, {}, {}, Colour::Green,
                Dash::Solid, 9.0F};
    Series bars{"", Series::Kind::Segments, {}, {}, Colour::Green, Dash::Solid, 1.5F};
    Series lineB = line, barsB = bars;
    const double x = p.costInPairs ? static_cast<double>(res.oraclePairs) : res.oracleMedianS;
    addPoint(line, bars, lineB, barsB, x, oracle, "oracle", std::nan(""), std::nan(""), std::nan(""), res.oracleMedianS,
             res.oracleMedianS, static_cast<double>(res.oraclePairs));
    a.series.insert(a.series.end(), {std::move(line), std::move(bars)});
    b.series.insert(b.series.end(), {std::move(lineB), std::move(barsB)});
    fig.panels = {std::move(a), std::move(b)};
    // The honest cost axis: run time and pair count rank the methods alike only if the time per pair
    // is about the same for all of them; say how far apart they are.
    if (!perPair.empty() && !p.costInPairs) {
      const auto [lo, hi] = std::minmax_element(perPair.begin(), perPair.end());
      const double spreadFactor = *hi / *lo;
      auto ns = [](double s) { return fixed(s * 1e9, 3); };  // 3 significant digits
      fig.footnote += "; run time per kernel pair " + ns(*lo) + "–" + ns(*hi) + " ns (" +
                      (spreadFactor > 2.0 ? "time and pairs disagree by up to " + fixed(spreadFactor, 2) + "×"
                                          : "time and pairs agree within 2×") +
                      ")";
    }
  }
};

}  // namespace

std::unique_ptr<Scene> makeErrorVsTimeScene() { return std::make_unique<ErrorVsTime>(); }

}  // namespace sphx::scenes
