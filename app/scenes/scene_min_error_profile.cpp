// Figs 1–2: the minimum E_r over h (in %) against r/r_c, and the neighbour count at that h (% of N),
// for particles spread in radius, one curve per γ. Every γ reuses the same sample, tree and densities.
#include <algorithm>
#include <numeric>

#include "scene_common.hpp"
#include "scenes_all.hpp"

namespace sphx::scenes {

namespace {

class MinErrorProfile final : public Scene {
 public:
  std::string name() const override { return "min-error-profile"; }
  std::string description() const override {
    return "Figs 1-2: minimum E_r and its N_n against r/r_c, one curve per gamma";
  }
  Needs needs(const SceneParams& p) const override {
    Needs n;
    for (const double g : p.gammas) {
      StudyNeed s;
      s.params = shellStudy(p);
      s.params.probes = RadialSpread{p.spread};
      s.params.gamma = g;
      s.depth = Depth::Optima;
      n.studies.push_back(s);
    }
    return n;
  }

  void build(const SceneParams& p, const Results& res, Rendered& out) const override {
    Figure& fig = out.figure;
    DataTable& table = out.table;
    fig.title = "Minimum relative error E_r and its neighbour count against radius";
    fig.rows = 1;
    fig.cols = 2;
    fig.footnote = "Plummer sphere, N = " + std::to_string(p.n) + ", r_c = " + fixed(p.rc, 4) + ", seed " +
                   std::to_string(p.seed) + ", " + std::to_string(p.spread) +
                   " particles spread in radius; one h for all particles, minimising E_r at each particle";
    Panel err, ngb;
    err.title = "(a) minimum E_r";
    err.x.label = "r / r_c";
    err.y.label = "min E_r (%)";
    err.y.log = true;
    err.x.log = true;
    err.legend = true;
    ngb.col = 1;
    ngb.title = "(b) neighbours at the optimum";
    ngb.x.label = "r / r_c";
    ngb.y.label = "N_n (% of N)";
    ngb.y.log = true;
    ngb.x.log = true;
    table.textColumns = {"gamma"};
    table.columns = {"id", "r_over_rc", "h_opt", "min_e_r", "n_ngb", "n_ngb_percent", "flags"};
    static const std::array<Colour, 6> colours = {Colour::Blue, Colour::Vermillion, Colour::Green,
                                                  Colour::Orange, Colour::Purple, Colour::SkyBlue};
    static const std::array<Dash, 6> dashes = {Dash::Solid, Dash::Dashed, Dash::DashDot,
                                               Dash::Dotted, Dash::Solid, Dash::Dashed};
    for (std::size_t g = 0; g < res.studies.size(); ++g) {
      const StudyResult& r = res.studies[g];
      const std::vector<std::size_t> order = byRadius(r);
      const std::string label = "γ = " + gammaText(r.params.gamma);
      Series se{label, Series::Kind::Line, {}, {}, colours[g], dashes[g], 2.0F};
      Series sn = se;
      std::vector<std::uint32_t> flags;
      for (const std::size_t q : order) {
        const Optimum& o = r.optima[q].byEr;
        flags.push_back(o.flags);
        const double x = r.radius[q] / p.rc;
        out.probes.push_back(probeInfo(r, q, p.rc, "γ = " + gammaText(r.params.gamma), o.h, o.nNgb, o.errors));
        for (const int panel : {0, 1}) out.anchors.push_back(Anchor{panel, x, out.probes.size() - 1});
        se.x.push_back(x);
        se.y.push_back(100.0 * o.errors.eR);
        sn.x.push_back(x);
        sn.y.push_back(percentOf(o.nNgb, p.n));
        table.add({gammaText(r.params.gamma)}, {static_cast<double>(r.probes.ids[q]), x, o.h, o.errors.eR,
                                                static_cast<double>(o.nNgb), percentOf(o.nNgb, p.n),
                                                static_cast<double>(o.flags)});
      }
      markFlagged(err, se, flags);
      markFlagged(ngb, sn, flags);
      err.series.push_back(std::move(se));
      ngb.series.push_back(std::move(sn));
    }
    fig.panels = {std::move(err), std::move(ngb)};
  }
};

}  // namespace

std::unique_ptr<Scene> makeMinErrorProfileScene() { return std::make_unique<MinErrorProfile>(); }

}  // namespace sphx::scenes
