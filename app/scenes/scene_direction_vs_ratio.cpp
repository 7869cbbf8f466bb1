// Fig. 10: the mean E_dir over each shell's probes against h/h_opt, where h_opt minimises E_mod, with
// bars of ± one standard deviation; one panel per r_c. It is where the paper's k = 2 comes from.
#include <cmath>

#include "scene_common.hpp"
#include "scenes_all.hpp"

namespace sphx::scenes {

namespace {

std::vector<double> ratios() {
  std::vector<double> t;
  for (int j = -4; j <= 8; ++j) t.push_back(std::exp2(j / 4.0));  // 0.5 … 4, four per octave
  return t;
}

class DirectionVsRatio final : public Scene {
 public:
  std::string name() const override { return "direction-vs-ratio"; }
  std::string description() const override {
    return "Fig 10: mean E_dir against h/h_opt per shell, for several r_c";
  }
  Needs needs(const SceneParams& p) const override {
    Needs n;
    for (const double rc : p.rcs) {
      StudyNeed s;
      SceneParams q = p;
      q.rc = rc;
      s.params = shellStudy(q);
      s.depth = Depth::Optima;
      s.modRatios = ratios();
      n.studies.push_back(s);
    }
    return n;
  }

  void build(const SceneParams& p, const Results& res, Rendered& out) const override {
    Figure& fig = out.figure;
    DataTable& table = out.table;
    const std::vector<double> t = ratios();
    fig.title = "Direction error against h / h_opt (h_opt minimises E_mod)";
    fig.rows = 1;
    fig.cols = static_cast<int>(res.studies.size());
    fig.footnote = "Plummer sphere, N = " + std::to_string(p.n) + ", γ = " + gammaText(p.gamma) + ", seed " +
                   std::to_string(p.seed) + ", " + std::to_string(p.perShell) +
                   " probes per shell; bars: ± one standard deviation over the shell; grey: k = 2 and E_dir = 0.1. "
                   "With one seed the sample only scales with r_c, and every relative error is invariant under that "
                   "scaling: the panels differ only when the samples do.";
    table.columns = {"r_c", "shell", "h_over_hopt", "mean_e_dir", "sd_e_dir", "count"};
    for (std::size_t c = 0; c < res.studies.size(); ++c) {
      const StudyResult& r = res.studies[c];
      const auto& shells = std::get<ShellProbes>(r.params.probes).shells;
      Panel panel;
      panel.col = static_cast<int>(c);
      panel.title = "r_c = " + fixed(r.params.rc, 4);
      panel.x.label = "h / h_opt";
      panel.y.label = c == 0 ? "E_dir" : "";
      panel.x.log = true;
      panel.x.range = std::array<double, 2>{0.45, 4.4};
      panel.y.range = std::array<double, 2>{0.0, 2.0};  // E_dir = |n_e − n_a| ≤ 2
      panel.legend = c == 0;
      panel.series.push_back(Series{"", Series::Kind::Segments, {2.0, 2.0, 0.45, 4.4}, {0.0, 2.0, 0.1, 0.1},
                                    Colour::Grey, Dash::Dotted, 1.5F});
      for (std::size_t s = 0; s < shells.size(); ++s) {
        Series mean{shellLabel(shells[s]), Series::Kind::Line, {}, {}, shellColour(s), shellDash(s), 2.0F};
        Series bars{"", Series::Kind::Segments, {}, {}, shellColour(s), Dash::Solid, 1.0F};
        // Each shell's bars sit slightly apart so the three never hide one another.
        const double shift = std::exp2((static_cast<double>(s) - 1.0) * 0.07);
        for (std::size_t k = 0; k < t.size(); ++k) {
          double sum = 0.0, sum2 = 0.0;
          int count = 0;
          for (std::size_t q = 0; q < r.probes.ids.size(); ++q) {
            if (r.probes.shell[q] != static_cast<int>(s)) continue;
            const double e = r.modRatio[k][q].eDir;
            if (!std::isfinite(e)) continue;
            sum += e;
            sum2 += e * e;
            ++count;
          }
          if (count == 0) continue;
          const double m = sum / count;
          const double sd = count > 1 ? std::sqrt(std::max(0.0, (sum2 - count * m * m) / (count - 1))) : 0.0;
          const double x = t[k] * shift;
          mean.x.push_back(x);
          mean.y.push_back(m);
          bars.x.insert(bars.x.end(), {x, x});
          bars.y.insert(bars.y.end(), {m - sd, m + sd});
          table.add({}, {r.params.rc, shells[s], t[k], m, sd, static_cast<double>(count)});
        }
        panel.series.push_back(std::move(mean));
        panel.series.push_back(std::move(bars));
      }
      fig.panels.push_back(std::move(panel));
    }
  }
};

}  // namespace

std::unique_ptr<Scene> makeDirectionVsRatioScene() { return std::make_unique<DirectionVsRatio>(); }

}  // namespace sphx::scenes
