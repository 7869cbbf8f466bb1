// Figs 11–13: per probe of each shell, N_n (% of N) and E_r (%) of the double-kernel recipe against
// plain E_r minimisation, each with its mean over the shell.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "scene_common.hpp"
#include "scenes_all.hpp"

namespace sphx::scenes {

namespace {

SceneParams recipe(SceneParams p) {
  if (p.method == Method::ErOptimal) p.method = Method::DoubleKernel;  // the recipe is compared with E_r min
  return p;
}

double finiteMean(const std::vector<double>& v) {
  double s = 0.0;
  int n = 0;
  for (const double x : v)
    if (std::isfinite(x)) {
      s += x;
      ++n;
    }
  return n > 0 ? s / n : std::nan("");
}

class DoubleKernel final : public Scene {
 public:
  std::string name() const override { return "double-kernel"; }
  std::string description() const override {
    return "Figs 11-13: N_n and E_r of the double kernel against E_r minimisation, per shell";
  }
  Needs needs(const SceneParams& p) const override {
    StudyNeed s = methodNeed(recipe(p));
    s.depth = Depth::DoubleKernel;
    return Needs{{s}, {}, 1, false};
  }

  void build(const SceneParams& params, const Results& res, Rendered& out) const override {
    Figure& fig = out.figure;
    DataTable& table = out.table;
    const SceneParams p = recipe(params);
    const StudyResult& r = res.studies.front();
    const auto& shells = std::get<ShellProbes>(r.params.probes).shells;
    fig.title = "Double kernel against E_r minimisation: neighbours and error per probe";
    fig.rows = static_cast<int>(shells.size());
    fig.cols = 2;
    fig.footnote = footnote(p, true) + "; thin lines: means over the shell";
    table.columns = {"shell", "index", "id", "r_over_rc", "dk_h_mod", "dk_n_ngb_percent", "dk_e_r", "er_h",
                     "er_n_ngb_percent", "er_e_r"};
    const std::string dkName = p.method == Method::DoubleKernel ? "double kernel, k = " + fixed(p.ratio, 3)
                                                                : methodLabel(p);
    for (std::size_t s = 0; s < shells.size(); ++s) {
      const std::vector<std::size_t> qs = shellByRadius(r, s);
      Panel nn, er;
      nn.row = er.row = static_cast<int>(s);
      er.col = 1;
      nn.title = shellLabel(shells[s]) + ": neighbours";
      er.title = shellLabel(shells[s]) + ": relative error";
      nn.y.label = "N_n (% of N)";
      er.y.label = "E_r (%)";
      nn.y.log = er.y.log = true;
      nn.x.label = er.x.label = s + 1 == shells.size() ? "probe, in order of r/r_c" : "";
      nn.legend = s == 0;
      Series dkN{dkName, Series::Kind::Line, {}, {}, Colour::Blue, Dash::Solid, 2.0F};
      Series erN{"min E_r", Series::Kind::Line, {}, {}, Colour::Vermillion, Dash::Dashed, 2.0F};
      Series dkE = dkN, erE = erN;
      std::vector<std::uint32_t> dkFlags, erFlags;
      for (std::size_t i = 0; i < qs.size(); ++i) {
        const std::size_t q = qs[i];
        const DoubleKernelEstimate& d = r.doubleKernel[q];
        const Optimum& o = r.optima[q].byEr;
        erFlags.push_back(o.flags);
        dkFlags.push_back(p.method == Method::DoubleKernel ? r.optima[q].byEmod.flags : 0U);
        const auto x = static_cast<double>(i + 1);
        for (Series* se : {&dkN, &erN, &dkE, &erE}) se->x.push_back(x);
        out.probes.push_back(probeInfo(r, q, p.rc, shellLabel(shells[s]), d.hMod, d.nNgbMod, d.errors));
        for (const int col : {0, 1})
          out.anchors.push_back(Anchor{static_cast<int>(2 * s) + col, x, out.probes.size() - 1});
        dkN.y.push_back(percentOf(d.nNgbMod, p.n));
        erN.y.push_back(percentOf(o.nNgb, p.n));
        dkE.y.push_back(100.0 * d.errors.eR);
        erE.y.push_back(100.0 * o.errors.eR);
        table.add({}, {shells[s], x, static_cast<double>(r.probes.ids[q]), r.radius[q] / p.rc, d.hMod,
                       dkN.y.back(), d.errors.eR, o.h, erN.y.back(), o.errors.eR});
      }
      const double x0 = 1.0, x1 = static_cast<double>(std::max<std::size_t>(qs.size(), 2));
      auto meanLine = [&](const Series& of) {
        const double m = finiteMean(of.y);
        return Series{"", Series::Kind::Line, {x0, x1}, {m, m}, of.colour, Dash::Dotted, 1.5F};
      };
      nn.series = {meanLine(dkN), meanLine(erN)};
      er.series = {meanLine(dkE), meanLine(erE)};
      markFlagged(nn, dkN, dkFlags);
      markFlagged(nn, erN, erFlags);
      markFlagged(er, dkE, dkFlags);
      markFlagged(er, erE, erFlags);
      for (Series* se : {&dkN, &erN}) nn.series.push_back(std::move(*se));
      for (Series* se : {&dkE, &erE}) er.series.push_back(std::move(*se));
      fig.panels.push_back(std::move(nn));
      fig.panels.push_back(std::move(er));
    }
  }
};

}  // namespace

std::unique_ptr<Scene> makeDoubleKernelScene() { return std::make_unique<DoubleKernel>(); }

}  // namespace sphx::scenes
