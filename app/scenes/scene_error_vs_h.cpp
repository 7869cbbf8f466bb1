// Fig. 9: E_r, E_mod and E_dir against h/r_c for particles at different radii, with both optima marked.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "scene_common.hpp"
#include "scenes_all.hpp"

namespace sphx::scenes {

namespace {

class ErrorVsH final : public Scene {
 public:
  std::string name() const override { return "error-vs-h"; }
  std::string description() const override {
    return "Fig 9: E_r, E_mod and E_dir against h/r_c for particles at different radii";
  }
  Needs needs(const SceneParams& p) const override {
    StudyNeed s;
    s.params = shellStudy(p);
    s.params.probes = RadialSpread{p.curveProbes};
    s.depth = Depth::Optima;
    return Needs{{s}, {}, 1, false};
  }

  void build(const SceneParams& p, const Results& res, Rendered& out) const override {
    Figure& fig = out.figure;
    DataTable& table = out.table;
    const StudyResult& r = res.studies.front();
    const std::size_t np = r.curves.size();
    fig.title = "Errors against the kernel size h for particles at different radii";
    fig.cols = static_cast<int>(std::min<std::size_t>(np, 5));
    fig.rows = static_cast<int>((np + 4) / 5);
    fig.footnote = footnote(p, false) + "; one h for all particles; dots mark min E_r (black) and min E_mod (blue)";
    const std::vector<std::size_t> order = byRadius(r);
    table.columns = {"id", "r_over_rc", "h_over_rc", "e_r", "e_mod", "e_dir", "n_ngb"};
    for (std::size_t i = 0; i < np; ++i) {
      const std::size_t q = order[i];
      const ErrorCurve& c = r.curves[q].curve;
      Panel panel;
      panel.row = static_cast<int>(i / 5);
      panel.col = static_cast<int>(i % 5);
      panel.title = "r/r_c = " + fixed(r.radius[q] / p.rc, 3);
      panel.x.label = panel.row + 1 == fig.rows ? "h / r_c" : "";
      panel.y.label = panel.col == 0 ? "error" : "";
      panel.x.log = panel.y.log = true;
      panel.y.range = std::array<double, 2>{1e-3, 3.0};
      panel.legend = i == 0;
      Series er{"E_r", Series::Kind::Line, {}, {}, Colour::Black, Dash::Solid, 2.0F};
      Series em{"E_mod", Series::Kind::Line, {}, {}, Colour::Blue, Dash::Dashed, 2.0F};
      Series ed{"E_dir", Series::Kind::Line, {}, {}, Colour::Vermillion, Dash::DashDot, 2.0F};
      for (std::size_t k = 0; k < c.computed; ++k) {
        const double x = r.h[k] / p.rc;
        er.x.push_back(x);
        er.y.push_back(c.eR[k]);
        em.x.push_back(x);
        em.y.push_back(c.eMod[k]);
        ed.x.push_back(x);
        ed.y.push_back(c.eDir[k]);
        table.add({}, {static_cast<double>(r.probes.ids[q]), r.radius[q] / p.rc, x, c.eR[k], c.eMod[k], c.eDir[k],
                       static_cast<double>(c.nNgb[k])});
      }
      const Optimum& oR = r.optima[q].byEr;
      const Optimum& oM = r.optima[q].byEmod;
      // The whole panel is this probe: an anchor at every h, so hovering anywhere in it selects it.
      out.probes.push_back(probeInfo(r, q, p.rc, "", oR.h, oR.nNgb, oR.errors));
      for (std::size_t k = 0; k < c.computed; ++k)
        out.anchors.push_back(Anchor{static_cast<int>(i), r.h[k] / p.rc, out.probes.size() - 1});
      Series mr{"", Series::Kind::Points, {oR.h / p.rc}, {oR.errors.eR}, Colour::Black, Dash::Solid, 9.0F};
      Series mm{"", Series::Kind::Points, {oM.h / p.rc}, {std::max(oM.errors.eMod, 1e-3)}, Colour::Blue,
                Dash::Solid, 9.0F};
      // A flagged optimum (README, "The global optimum") is a cross instead of a dot.
      if ((oR.flags & kMarkedOptimum) != 0U) {
        mr.marker = Marker::Cross;
        mr.width = 13.0F;
      }
      if ((oM.flags & kMarkedOptimum) != 0U) {
        mm.marker = Marker::Cross;
        mm.width = 13.0F;
      }
      panel.series = {std::move(er), std::move(em), std::move(ed), std::move(mr), std::move(mm)};
      fig.panels.push_back(std::move(panel));
    }
  }
};

}  // namespace

std::unique_ptr<Scene> makeErrorVsHScene() { return std::make_unique<ErrorVsH>(); }

}  // namespace sphx::scenes
