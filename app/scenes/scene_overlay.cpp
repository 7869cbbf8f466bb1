// Figs 3–5: the exact ∇P/ρ (vertical, toward the centre) beside the SPH vector, whose length is its
// modulus and which is turned clockwise by Θ = acos(n_e·n_a) (the paper's Sect. 3.1 drawing).
#include <algorithm>
#include <cmath>
#include <numeric>

#include "scene_common.hpp"
#include "scenes_all.hpp"
#include "sphx/stats.hpp"

namespace sphx::scenes {

namespace {

constexpr double kLongest = 4.0;    // the panel's longest arrow, in probe spacings
constexpr double kHead = 0.28;      // arrow-head length
constexpr double kHeadAngle = 0.45;  // half-angle of the head, radians
constexpr double kOffset = 0.32;    // SPH arrow beside the exact one

void arrow(Series& s, double x0, double y0, double dx, double dy) {
  const double x1 = x0 + dx, y1 = y0 + dy;
  s.x.insert(s.x.end(), {x0, x1});
  s.y.insert(s.y.end(), {y0, y1});
  const double len = std::hypot(dx, dy);
  if (len == 0.0) return;
  const double ux = dx / len, uy = dy / len, head = std::min(kHead, 0.5 * len);
  for (const double sgn : {-1.0, 1.0}) {
    const double c = std::cos(kHeadAngle), sn = sgn * std::sin(kHeadAngle);
    s.x.insert(s.x.end(), {x1, x1 - head * (c * ux - sn * uy)});
    s.y.insert(s.y.end(), {y1, y1 - head * (sn * ux + c * uy)});
  }
}

class Overlay final : public Scene {
 public:
  std::string name() const override { return "overlay"; }
  std::string description() const override {
    return "Figs 3-5: exact and SPH grad P/rho at the probes of the shells r/r_c = 0, 1, 2";
  }
  Needs needs(const SceneParams& p) const override { return Needs{{methodNeed(p)}, {}, 1, false}; }

  void build(const SceneParams& p, const Results& res, Rendered& out) const override {
    Figure& fig = out.figure;
    DataTable& table = out.table;
    const StudyResult& r = res.studies.front();
    const auto& shells = std::get<ShellProbes>(r.params.probes).shells;
    fig.title = "Exact and SPH ∇P/ρ in three radial zones";
    fig.rows = static_cast<int>(shells.size());
    fig.cols = 1;
    fig.footnote = footnote(p, true) + ". Exact vectors point toward the centre (down); the SPH vector is "
                   "turned clockwise by Θ.";
    table.textColumns = {"method"};
    table.columns = {"shell", "id", "r_over_rc", "h", "n_ngb", "exact_modulus", "sph_modulus", "theta_rad", "e_r",
                     "e_mod", "e_dir", "cos_theta"};
    for (std::size_t s = 0; s < shells.size(); ++s) {
      const std::vector<std::size_t> qs = shellByRadius(r, s);
      std::vector<ProbeEstimate> est;
      double longest = 0.0;
      for (const std::size_t q : qs) {
        est.push_back(methodEstimate(p, r, q));
        const double e = r.curves[q].exact.norm(), a = est.back().field.norm();
        if (std::isfinite(e)) longest = std::max(longest, e);
        if (std::isfinite(a)) longest = std::max(longest, a);
      }
      const double scale = longest > 0.0 ? kLongest / longest : 1.0;
      Panel panel;
      panel.row = static_cast<int>(s);
      panel.equalAspect = true;
      panel.x.label = s + 1 == shells.size() ? "probe, in order of r/r_c" : "";
      panel.y.visible = false;
      // Room on the right for the legend, the same in every panel so the three line up.
      panel.x.range = std::array<double, 2>{-0.8, static_cast<double>(qs.size()) + 7.5};
      for (std::size_t t = 0; t < qs.size(); t += 5) panel.x.ticks.push_back(static_cast<double>(t));  // not under the legend
      panel.y.range = std::array<double, 2>{-kLongest - 0.4, 0.4};
      Series exact{"exact ∇P/ρ", Series::Kind::Segments, {}, {}, Colour::Black, Dash::Solid, 2.0F};
      Series sph{methodLabel(p), Series::Kind::Segments, {}, {}, Colour::Vermillion, Dash::Solid, 2.0F};
      std::vector<double> eR, cosT;
      for (std::size_t i = 0; i < qs.size(); ++i) {
        const std::size_t q = qs[i];
        const double e = r.curves[q].exact.norm();
        const ProbeEstimate& pe = est[i];
        const double a = pe.field.norm();
        const double cosTheta = std::clamp(pe.errors.cosTheta, -1.0, 1.0);
        const double theta = std::acos(cosTheta);
        const double x = static_cast<double>(i);
        arrow(exact, x - 0.5 * kOffset, 0.0, 0.0, -scale * e);
        // Down is (0, −1); turned clockwise by Θ it becomes (−sin Θ, −cos Θ).
        if (std::isfinite(theta) && std::isfinite(a))
          arrow(sph, x + 0.5 * kOffset, 0.0, -scale * a * std::sin(theta), -scale * a * cosTheta);
        out.probes.push_back(probeInfo(r, q, p.rc, shellLabel(shells[s]), pe.h, pe.nNgb, pe.errors));
        out.anchors.push_back(Anchor{static_cast<int>(s), x, out.probes.size() - 1});
        eR.push_back(pe.errors.eR);
        cosT.push_back(cosTheta);
        table.add({methodName(p.method)}, {shells[s], static_cast<double>(r.probes.ids[q]), r.radius[q] / p.rc, pe.h,
                                           static_cast<double>(pe.nNgb), e, a, theta, pe.errors.eR, pe.errors.eMod,
                                           pe.errors.eDir, pe.errors.cosTheta});
      }
      panel.title = shellLabel(shells[s]) + ":  median E_r = " + fixed(100.0 * median(eR), 3) +
                    " %,  median cos Θ = " + fixed(median(cosT), 3);
      // No arrow leaves its panel: an SPH vector turned by more than 90° points up, one turned left of
      // the first probe reaches past the axis.
      double top = panel.y.range->at(1), left = panel.x.range->at(0);
      for (const Series* ser : {&exact, &sph}) {
        for (const double y : ser->y) top = std::max(top, y + 0.3);
        for (const double x : ser->x) left = std::min(left, x - 0.3);
      }
      panel.y.range->at(1) = top;
      panel.x.range->at(0) = left;
      panel.legend = s == 0;
      panel.series = {std::move(exact), std::move(sph)};
      fig.panels.push_back(std::move(panel));
    }
    // The same x range in every panel, so the probes line up.
    double left = 0.0;
    for (const Panel& panel : fig.panels) left = std::min(left, panel.x.range->at(0));
    for (Panel& panel : fig.panels) panel.x.range->at(0) = left;
  }
};

}  // namespace

std::unique_ptr<Scene> makeOverlayScene() { return std::make_unique<Overlay>(); }

}  // namespace sphx::scenes
