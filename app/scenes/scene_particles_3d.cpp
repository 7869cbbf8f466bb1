// New: the sphere itself in 3-D, for a classroom. The sample's particles as points (coloured by r/r_c,
// plain grey, or, from one whole-field run at the fixed neighbour count, by the density error or E_r),
// the shells r/r_c = 1 and 2 as translucent spheres with a marker at the centre, and the exact and SPH
// ∇P/ρ at the shell probes as arrows: the very estimates the overlay draws (methodEstimate), so every
// method and h/h_opt act here as there. Coordinates are r/r_c; the camera is fixed.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "scene_common.hpp"
#include "scenes_all.hpp"
#include "sphx/stats.hpp"

namespace sphx::scenes {

namespace {

constexpr double kShownRadius = 3.0;    // particles beyond r = 3 r_c are left out (the tail would fill the view)
constexpr double kLongestArrow = 0.6;   // the longest exact arrow, in r_c
constexpr double kCameraDistance = 9.6;  // in r_c: the outer shell (radius 2) fills most of the height
constexpr double kAzimuth = 35.0, kElevation = 22.0;  // degrees

bool wholeField(const SceneParams& p) { return p.colouring == "density-error" || p.colouring == "er"; }

// The colour scale of positive errors: whole decades around the 5th to 95th percentile.
ColourScale errorScale(const std::string& label, const std::vector<double>& v) {
  std::vector<double> pos;
  for (const double x : v)
    if (std::isfinite(x) && x > 0.0) pos.push_back(x);
  ColourScale s{label, 1e-3, 1.0, true};
  if (pos.empty()) return s;
  s.lo = std::pow(10.0, std::floor(std::log10(std::max(quantile(pos, 0.05), 1e-6))));
  s.hi = std::pow(10.0, std::ceil(std::log10(std::max(quantile(pos, 0.95), 1e-6))));
  if (s.hi <= s.lo) s.hi = 10.0 * s.lo;
  return s;
}

class Particles3d final : public Scene {
 public:
  std::string name() const override { return "particles-3d"; }
  std::string description() const override {
    return "The sample in 3-D: particles, the shells r/r_c = 0, 1, 2 and exact and SPH grad P/rho at the probes";
  }
  Needs needs(const SceneParams& p) const override {
    Needs n;
    StudyNeed s = methodNeed(p);
    s.positions = true;
    n.studies.push_back(std::move(s));
    if (wholeField(p)) {
      FieldNeed f;
      f.kind = FieldNeed::Kind::Single;
      f.neighbourPercent = p.neighbourPercent;
      f.perParticle = true;
      n.fields.push_back(f);
    }
    return n;
  }

  void build(const SceneParams& p, const Results& res, Rendered& out) const override {
    Figure& fig = out.figure;
    DataTable& table = out.table;
    const StudyResult& r = res.studies.front();
    const auto& shells = std::get<ShellProbes>(r.params.probes).shells;
    fig.title = "The Plummer sphere in 3-D: exact and SPH ∇P/ρ at the shell probes";
    Scene3D scene;

    // The particles inside r = 3 r_c, with the scalar of the chosen colouring.
    const Positions& x = r.positions;
    const FieldResult* field = res.fields.empty() ? nullptr : &res.fields.front();
    const std::vector<double>* perParticle =
        field == nullptr ? nullptr : (p.colouring == "er" ? &field->eR : &field->densityError);
    std::vector<double> shownValues;
    std::size_t shown = 0;
    for (Eigen::Index j = 0; j < x.cols(); ++j) {
      const Vec3 u = x.col(j) / p.rc;
      if (!(u.norm() < kShownRadius)) continue;
      ++shown;
      scene.points.xyz.insert(scene.points.xyz.end(), {u.x(), u.y(), u.z()});
      if (p.colouring == "r") scene.points.scalar.push_back(u.norm());
      if (perParticle != nullptr) {
        const double v = (*perParticle)[static_cast<std::size_t>(j)];
        scene.points.scalar.push_back(v);
        shownValues.push_back(v);
      }
    }
    scene.points.size = 3.0F;
    scene.points.colour = Colour::Grey;
    if (p.colouring == "r") scene.scale = ColourScale{"r / r_c", 0.0, kShownRadius, false};
    if (p.colouring == "density-error") scene.scale = errorScale("density error |ρ_SPH/ρ − 1|", shownValues);
    if (p.colouring == "er") scene.scale = errorScale("E_r of each particle", shownValues);

    // The shells: a marker at the centre, translucent spheres at r/r_c = 1, 2 (the shells' colours).
    for (std::size_t s = 0; s < shells.size(); ++s) {
      Sphere3D sphere;
      if (shells[s] <= 0.0) {
        sphere.radius = 0.06;
        sphere.colour = Colour::Black;
        sphere.opacity = 1.0;
      } else {
        sphere.radius = shells[s];
        sphere.colour = shellColour(s);
        sphere.opacity = s + 1 == shells.size() ? 0.12 : 0.18;
      }
      scene.spheres.push_back(sphere);
    }

    // The arrows at the probes, shell by shell in order of radius (the overlay's order, so a probe's
    // index is the same in both views).
    Arrows3D exact{"exact ∇P/ρ", {}, {}, 1.0, Colour::Black};
    Arrows3D sph{methodLabel(p), {}, {}, 1.0, Colour::Vermillion};
    double longest = 0.0;
    table.textColumns = {"method"};
    table.columns = {"shell", "id", "r_over_rc", "x_over_rc", "y_over_rc", "z_over_rc", "exact_x", "exact_y", "exact_z",
                     "sph_x", "sph_y", "sph_z", "h", "n_ngb", "e_r", "e_mod", "e_dir"};
    for (std::size_t s = 0; s < shells.size(); ++s) {
      for (const std::size_t q : shellByRadius(r, s)) {
        const ProbeEstimate pe = methodEstimate(p, r, q);
        const Vec3 e = r.curves[q].exact;
        const Vec3 at = r.positions.col(static_cast<Eigen::Index>(r.probes.ids[q])) / p.rc;
        for (Arrows3D* a : {&exact, &sph}) a->base.insert(a->base.end(), {at.x(), at.y(), at.z()});
        exact.vector.insert(exact.vector.end(), {e.x(), e.y(), e.z()});
        sph.vector.insert(sph.vector.end(), {pe.field.x(), pe.field.y(), pe.field.z()});
        if (std::isfinite(e.norm())) longest = std::max(longest, e.norm());
        out.probes.push_back(probeInfo(r, q, p.rc, shellLabel(shells[s]), pe.h, pe.nNgb, pe.errors));
        out.anchors.push_back(Anchor{0, static_cast<double>(out.probes.size() - 1), out.probes.size() - 1});
        table.add({methodName(p.method)},
                  {shells[s], static_cast<double>(r.probes.ids[q]), r.radius[q] / p.rc, at.x(), at.y(), at.z(), e.x(),
                   e.y(), e.z(), pe.field.x(), pe.field.y(), pe.field.z(), pe.h, static_cast<double>(pe.nNgb),
                   pe.errors.eR, pe.errors.eMod, pe.errors.eDir});
      }
    }
    exact.scale = sph.scale = longest > 0.0 ? kLongestArrow / longest : 1.0;
    scene.arrows = {std::move(exact), std::move(sph)};

    std::vector<double> eR;
    for (const ProbeInfo& info : out.probes) eR.push_back(info.errors.eR);
    scene.notes = {"translucent spheres: r/r_c = 1 (blue), 2 (green), with their equators; black dot: the centre",
                   "arrows: " + std::to_string(out.probes.size()) + " shell probes, median E_r = " +
                       fixed(100.0 * median(eR), 3) + " %"};

    const double az = kAzimuth * std::numbers::pi / 180.0, el = kElevation * std::numbers::pi / 180.0;
    scene.camera.position = {kCameraDistance * std::cos(el) * std::sin(az), -kCameraDistance * std::cos(el) * std::cos(az),
                             kCameraDistance * std::sin(el)};
    scene.camera.focalPoint = {0.0, 0.0, 0.0};
    scene.camera.viewUp = {0.0, 0.0, 1.0};
    scene.camera.viewAngle = 30.0;

    std::string colouring = p.colouring == "r"    ? "points coloured by r/r_c"
                            : p.colouring == "grey" ? "points grey"
                                                 : std::string("points coloured by ") +
                                                       (p.colouring == "er" ? "E_r" : "the density error") +
                                                       " of one whole-field run at N_n = " + fixed(p.neighbourPercent, 2) +
                                                       " % of N";
    fig.footnote = footnote(p, true) + ". " + std::to_string(shown) + " of " + std::to_string(x.cols()) +
                   " particles inside r = 3 r_c shown, " + colouring + "; arrow length ∝ |∇P/ρ|, the longest exact one " +
                   fixed(kLongestArrow, 2) + " r_c.";
    fig.scene3d = std::move(scene);
  }
};

}  // namespace

std::unique_ptr<Scene> makeParticles3dScene() { return std::make_unique<Particles3d>(); }

}  // namespace sphx::scenes
