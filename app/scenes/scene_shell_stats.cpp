// Figs 6–8: for the probes of each shell, E_r and E_mod (%) at the chosen h, cos Θ, and N_n (% of N).
#include <algorithm>

#include "scene_common.hpp"
#include "scenes_all.hpp"

namespace sphx::scenes {

namespace {

class ShellStats final : public Scene {
 public:
  std::string name() const override { return "shell-stats"; }
  std::string description() const override {
    return "Figs 6-8: E_r, E_mod, cos(Theta) and N_n for the probes of each shell";
  }
  Needs needs(const SceneParams& p) const override { return Needs{{methodNeed(p)}, {}, 1, false}; }

  void build(const SceneParams& p, const Results& res, Rendered& out) const override {
    Figure& fig = out.figure;
    DataTable& table = out.table;
    const StudyResult& r = res.studies.front();
    const auto& shells = std::get<ShellProbes>(r.params.probes).shells;
    fig.title = "Errors, direction and neighbour count per probe in the three shells";
    fig.rows = 2;
    fig.cols = 2;
    fig.footnote = footnote(p, true) + "; E_mod < 10⁻⁷ % (rounding) drawn at 10⁻⁷ %";
    struct Quantity {
      const char* title;
      const char* label;
      bool log;
    };
    const std::array<Quantity, 4> qty = {{{"(a) relative error", "E_r (%)", true},
                                          {"(b) modulus error", "E_mod (%)", true},
                                          {"(c) direction", "cos Θ", false},
                                          {"(d) neighbours", "N_n (% of N)", true}}};
    std::array<Panel, 4> panels;
    for (std::size_t k = 0; k < 4; ++k) {
      panels[k].title = qty[k].title;
      panels[k].row = static_cast<int>(k / 2);
      panels[k].col = static_cast<int>(k % 2);
      panels[k].x.label = "probe, in order of r/r_c";
      panels[k].y.label = qty[k].label;
      panels[k].y.log = qty[k].log;
    }
    panels[0].legend = true;
    // At an E_mod-optimal h_mod, E_mod sits at a root of |a| − |e|: what remains is rounding, whose
    // digits would only be noise on a log axis.
    panels[1].y.floor = 100.0 * kEmodRoundingFloor;
    table.columns = {"shell", "index", "id", "r_over_rc", "h", "e_r", "e_mod", "e_dir", "cos_theta", "n_ngb_percent"};
    for (std::size_t s = 0; s < shells.size(); ++s) {
      const std::vector<std::size_t> qs = shellByRadius(r, s);
      std::array<Series, 4> ser;
      std::vector<std::uint32_t> flags;
      for (Series& x : ser) {
        x.name = shellLabel(shells[s]);
        x.colour = shellColour(s);
        x.dash = shellDash(s);
      }
      for (std::size_t i = 0; i < qs.size(); ++i) {
        const ProbeEstimate e = methodEstimate(p, r, qs[i]);
        flags.push_back(e.optimumFlags);
        const auto x = static_cast<double>(i + 1);
        const std::array<double, 4> y = {100.0 * e.errors.eR, 100.0 * e.errors.eMod, e.errors.cosTheta,
                                         percentOf(e.nNgb, p.n)};
        out.probes.push_back(probeInfo(r, qs[i], p.rc, shellLabel(shells[s]), e.h, e.nNgb, e.errors));
        for (std::size_t k = 0; k < 4; ++k) {
          ser[k].x.push_back(x);
          ser[k].y.push_back(y[k]);
          out.anchors.push_back(Anchor{static_cast<int>(k), x, out.probes.size() - 1});
        }
        table.add({}, {shells[s], x, static_cast<double>(r.probes.ids[qs[i]]), r.radius[qs[i]] / p.rc, e.h,
                       e.errors.eR, e.errors.eMod, e.errors.eDir, e.errors.cosTheta, y[3]});
      }
      for (std::size_t k = 0; k < 4; ++k) {
        markFlagged(panels[k], ser[k], flags);
        panels[k].series.push_back(std::move(ser[k]));
      }
    }
    fig.panels.assign(panels.begin(), panels.end());
  }
};

}  // namespace

std::unique_ptr<Scene> makeShellStatsScene() { return std::make_unique<ShellStats>(); }

}  // namespace sphx::scenes
