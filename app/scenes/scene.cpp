#include "scene.hpp"

#include <cmath>
#include <stdexcept>

#include "scenes_all.hpp"
#include "sphx/smoothing.hpp"

namespace sphx::scenes {

std::string methodName(Method m) {
  switch (m) {
    case Method::ErOptimal: return "er-optimal";
    case Method::DoubleKernel: return "double-kernel";
    case Method::FixedCount: return "fixed-count";
    case Method::EtaRule: return "eta-rule";
  }
  return "?";
}

Method parseMethod(const std::string& name) {
  for (const Method m : {Method::ErOptimal, Method::DoubleKernel, Method::FixedCount, Method::EtaRule})
    if (methodName(m) == name) return m;
  throw std::invalid_argument("unknown method '" + name +
                              "' (expected er-optimal, double-kernel, fixed-count or eta-rule)");
}

std::string kernelLabel(KernelKind k) {
  switch (k) {
    case KernelKind::M4: return "cubic-spline kernel";
    case KernelKind::M5: return "quartic-spline kernel M5";
    case KernelKind::M6: return "quintic-spline kernel M6";
    case KernelKind::WendlandC2: return "Wendland C2 kernel";
    case KernelKind::WendlandC4: return "Wendland C4 kernel";
    case KernelKind::WendlandC6: return "Wendland C6 kernel";
  }
  return kernelName(k) + " kernel";
}

namespace {
void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}
bool positive(double v) { return std::isfinite(v) && v > 0.0; }
}  // namespace

void validate(const SceneParams& p) {
  require(p.n >= 100 && p.n <= 2000000, "N must lie in [100, 2000000]");
  require(positive(p.rc) && p.rc <= 100.0, "r_c must lie in (0, 100]");
  require(positive(p.gamma) && p.gamma <= 10.0, "gamma must lie in (0, 10]");
  require(positive(p.ratio) && p.ratio <= 16.0, "the kernel ratio k = h_dir/h_mod must lie in (0, 16]");
  require(positive(p.hRatio) && p.hRatio <= 16.0, "h/h_opt must lie in (0, 16]");
  require(positive(p.neighbourPercent) && p.neighbourPercent < 100.0, "the neighbour percentage must lie in (0, 100)");
  require(std::isfinite(p.eta) && p.eta > 0.69 && p.eta <= 10.0, "eta must lie in (0.69, 10] (the eta rule has no h below pi^(-1/3))");
  // The kernel's own lower end of η (above 0.69 for the Wendland kernels), where the η rule is used.
  require(static_cast<std::size_t>(p.kernel) < kKernelKinds.size(), "unknown kernel");
  if (p.method == Method::EtaRule) checkEtaRule(p.eta, p.n, p.kernel);
  require(p.perShell >= 1 && p.perShell * 3 <= p.n, "probes per shell must lie in [1, N/3]");
  require(p.spread >= 2 && p.spread <= p.n, "the radial spread needs 2 to N probes");
  require(p.curveProbes >= 1 && p.curveProbes <= 20, "error-vs-h draws 1 to 20 particles");
  require(p.hValues >= 10 && p.hValues <= 2000, "the h grid needs 10 to 2000 values");
  require(!p.gammas.empty() && p.gammas.size() <= 6, "min-error-profile takes 1 to 6 values of gamma");
  for (const double g : p.gammas) require(positive(g) && g <= 10.0, "every gamma must lie in (0, 10]");
  require(!p.rcs.empty() && p.rcs.size() <= 6, "direction-vs-ratio takes 1 to 6 values of r_c");
  for (const double r : p.rcs) require(positive(r) && r <= 100.0, "every r_c must lie in (0, 100]");
  require(p.repeat >= 1 && p.repeat <= 100, "repeat must lie in [1, 100]");
  require(p.window.lo >= 0.0 && p.window.lo < p.window.hi && p.window.hi <= 100.0,
          "the neighbour window must satisfy 0 <= LO < HI <= 100 (% of N)");
  require(p.colouring == "r" || p.colouring == "grey" || p.colouring == "density-error" || p.colouring == "er",
          "the colouring must be r, grey, density-error or er");
}

double hOverHopt(const SceneParams& p) { return p.method == Method::DoubleKernel ? p.ratio : p.hRatio; }

void setHOverHopt(SceneParams& p, double value) { (p.method == Method::DoubleKernel ? p.ratio : p.hRatio) = value; }

std::string hOverHoptLabel(Method m) { return m == Method::DoubleKernel ? "k = h_dir/h_mod" : "h/h_opt"; }

std::vector<std::string> sceneNames() {
  return {"overlay", "min-error-profile", "shell-stats", "error-vs-h", "direction-vs-ratio", "double-kernel",
          "error-vs-time", "particles-3d", "kernel-comparison"};
}

std::unique_ptr<Scene> makeScene(const std::string& name) {
  if (name == "overlay") return makeOverlayScene();
  if (name == "min-error-profile") return makeMinErrorProfileScene();
  if (name == "shell-stats") return makeShellStatsScene();
  if (name == "error-vs-h") return makeErrorVsHScene();
  if (name == "direction-vs-ratio") return makeDirectionVsRatioScene();
  if (name == "double-kernel") return makeDoubleKernelScene();
  if (name == "error-vs-time") return makeErrorVsTimeScene();
  if (name == "particles-3d") return makeParticles3dScene();
  if (name == "kernel-comparison") return makeKernelComparisonScene();
  std::string known;
  for (const std::string& n : sceneNames()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown scene '" + name + "' (expected one of " + known + ")");
}

Rendered runScene(const Scene& scene, const SceneParams& p, Workbench& bench, const std::string& title,
                  const Control& control) {
  validate(p);
  const Results results = bench.fulfil(scene.needs(p), control);
  Rendered out;
  scene.build(p, results, out);
  if (!title.empty()) out.figure.title = title;
  validate(out.figure);
  return out;
}

std::size_t nearestProbe(const Rendered& r, int panel, double x, double radius) {
  std::size_t best = kNoProbe;
  double bestD = radius;
  for (const Anchor& a : r.anchors) {
    if (a.panel != panel) continue;
    const double d = std::abs(a.x - x);
    if (d <= bestD) {
      bestD = d;
      best = a.probe;
    }
  }
  return best;
}

bool linkProbe(Rendered& r, std::size_t q) {
  if (r.linked.empty() || q >= r.probes.size() || q == r.linkedProbe) return false;
  for (const LinkedPanel& l : r.linked) {
    Panel& panel = r.figure.panels.at(static_cast<std::size_t>(l.panel));
    panel.series.resize(l.keep);
    const std::vector<Series>& mine = l.byProbe.at(q);
    panel.series.insert(panel.series.end(), mine.begin(), mine.end());
    if (!l.titles.empty()) panel.title = l.titles.at(q);
  }
  r.linkedProbe = q;
  return true;
}

ProbeInfo probeInfo(const StudyResult& r, std::size_t q, double rc, const std::string& shell, double h,
                    std::uint32_t nNgb, const ErrorTerms& e) {
  ProbeInfo info;
  info.id = r.probes.ids[q];
  info.rOverRc = r.radius[q] / rc;
  info.shell = shell;
  info.h = h;
  info.nNgb = nNgb;
  info.errors = e;
  const ErrorCurve& c = r.curves[q].curve;
  info.hGrid.assign(r.h.begin(), r.h.begin() + static_cast<std::ptrdiff_t>(c.computed));
  info.eR.assign(c.eR.begin(), c.eR.begin() + static_cast<std::ptrdiff_t>(c.computed));
  info.eMod.assign(c.eMod.begin(), c.eMod.begin() + static_cast<std::ptrdiff_t>(c.computed));
  info.eDir.assign(c.eDir.begin(), c.eDir.begin() + static_cast<std::ptrdiff_t>(c.computed));
  if (!r.optima.empty()) {
    info.hOptEr = r.optima[q].byEr.h;
    info.hOptEmod = r.optima[q].byEmod.h;
    info.optimumFlags = r.optima[q].byEr.flags;
    info.global = r.optima[q].globalEr;
    info.windowed = !r.params.optimum.window.whole();
  }
  return info;
}

}  // namespace sphx::scenes
