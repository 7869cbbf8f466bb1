#include "scene_common.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numeric>

namespace sphx::scenes {

StudyParams shellStudy(const SceneParams& p) {
  StudyParams s;
  s.n = p.n;
  s.rc = p.rc;
  s.seed = p.seed;
  s.gamma = p.gamma;
  s.kernel = p.kernel;
  s.probes = ShellProbes{p.perShell, {0.0, 1.0, 2.0}};
  s.hValues = p.hValues;
  s.ratio = p.ratio;
  // h/h_opt scales the modulus rule's h where the method's h comes from a rule (the double kernel's
  // slider is k itself).
  if (p.method == Method::FixedCount || p.method == Method::EtaRule) s.modulusScale = p.hRatio;
  s.optimum = OptimumOptions{p.window, p.emodChoice};
  if (p.method == Method::FixedCount) {
    const auto count = static_cast<std::size_t>(std::llround(p.neighbourPercent / 100.0 * static_cast<double>(p.n)));
    s.modulus = ModulusFromCount{std::max<std::size_t>(count, 1)};
  } else if (p.method == Method::EtaRule) {
    s.modulus = ModulusFromEta{p.eta};
  } else {
    s.modulus = ModulusFromEmod{};
  }
  return s;
}

StudyNeed methodNeed(const SceneParams& p) {
  StudyNeed need;
  need.params = shellStudy(p);
  if (p.method == Method::ErOptimal) {
    need.depth = Depth::Optima;
    need.fieldAtErOptimum = true;
    need.erScale = p.hRatio;
  } else {
    need.depth = Depth::DoubleKernel;
  }
  return need;
}

ProbeEstimate methodEstimate(const SceneParams& p, const StudyResult& r, std::size_t q) {
  ProbeEstimate e;
  if (p.method == Method::ErOptimal) {
    const Optimum& o = r.erAt[q];
    e.field = o.field;
    e.errors = o.errors;
    e.h = o.h;
    e.nNgb = o.nNgb;
    e.optimumFlags = o.flags;
  } else {
    const DoubleKernelEstimate& d = r.doubleKernel[q];
    e.field = d.field;
    e.errors = d.errors;
    e.h = d.hMod;
    e.nNgb = d.nNgbMod;
    if (p.method == Method::DoubleKernel) e.optimumFlags = r.optima[q].byEmod.flags;
  }
  return e;
}

namespace {
// ", h × 1.5" when h/h_opt scales a rule's h.
std::string scaledText(const SceneParams& p) { return p.hRatio == 1.0 ? std::string() : ", h × " + fixed(p.hRatio, 3); }
}  // namespace

std::string methodLabel(const SceneParams& p) {
  switch (p.method) {
    case Method::ErOptimal:
      return p.hRatio == 1.0 ? std::string("SPH at the E_r-optimal h") : "SPH at h = " + fixed(p.hRatio, 3) + " h_opt(E_r)";
    case Method::DoubleKernel:
      return "double kernel: h_mod at |a| = |e| (" + modulusChoiceName(p.emodChoice) + "), h_dir = " + fixed(p.ratio, 3) +
             " h_mod";
    case Method::FixedCount:
      return "N_n = " + fixed(p.neighbourPercent, 2) + " % of N" + scaledText(p) +
             (p.ratio == 1.0 ? std::string(" (single kernel)") : ", h_dir = " + fixed(p.ratio, 3) + " h_mod");
    case Method::EtaRule:
      return "η rule: h = " + fixed(p.eta, 2) + " (m/ρ)^(1/3)" + scaledText(p) +
             (p.ratio == 1.0 ? std::string(" (single kernel)") : ", h_dir = " + fixed(p.ratio, 3) + " h_mod");
  }
  return "";
}

void markFlagged(Panel& panel, const Series& line, const std::vector<std::uint32_t>& flags) {
  // One legend entry per panel.
  const bool named = std::any_of(panel.series.begin(), panel.series.end(),
                                 [](const Series& s) { return s.marker == Marker::Cross && !s.name.empty(); });
  Series marks{named ? "" : "× flagged optimum", Series::Kind::Points, {}, {}, line.colour, Dash::Solid, 13.0F,
               Marker::Cross};
  for (std::size_t i = 0; i < flags.size() && i < line.x.size(); ++i)
    if ((flags[i] & kMarkedOptimum) != 0U && std::isfinite(line.y[i])) {
      marks.x.push_back(line.x[i]);
      marks.y.push_back(line.y[i]);
    }
  if (!marks.x.empty()) panel.series.push_back(std::move(marks));
}

std::vector<std::size_t> byRadius(const StudyResult& r) {
  std::vector<std::size_t> order(r.radius.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return r.radius[a] < r.radius[b]; });
  return order;
}

std::vector<std::size_t> shellByRadius(const StudyResult& r, std::size_t s) {
  std::vector<std::size_t> qs;
  for (const std::size_t q : byRadius(r))
    if (r.probes.shell[q] == static_cast<int>(s)) qs.push_back(q);
  return qs;
}

std::string shellLabel(double shell) {
  static const std::array<const char*, 3> names = {"inner", "middle", "outer"};
  const auto i = static_cast<std::size_t>(std::llround(shell));
  std::string s = "r/r_c ≈ " + fixed(shell, 2);
  if (std::abs(shell - static_cast<double>(i)) < 1e-12 && i < names.size()) s += std::string(" (") + names[i] + ")";
  return s;
}

Colour shellColour(std::size_t shell) {
  static const std::array<Colour, 3> c = {Colour::Vermillion, Colour::Blue, Colour::Green};
  return c[shell % c.size()];
}

Dash shellDash(std::size_t shell) {
  static const std::array<Dash, 3> d = {Dash::Solid, Dash::Dashed, Dash::DashDot};
  return d[shell % d.size()];
}

std::string fixed(double v, int digits) {
  // Shortest of %.{digits}g, so 0.25 prints as 0.25 and 2 as 2.
  std::array<char, 64> buf{};
  std::snprintf(buf.data(), buf.size(), "%.*g", digits, v);
  return buf.data();
}

std::string gammaText(double gamma) {
  for (int den = 1; den <= 5; ++den) {
    const double num = gamma * den;
    if (std::abs(num - std::round(num)) < 1e-9 * den) {
      const long n = std::lround(num);
      return den == 1 ? std::to_string(n) : std::to_string(n) + "/" + std::to_string(den);
    }
  }
  return fixed(gamma, 4);
}

std::string footnote(const SceneParams& p, bool withMethod) {
  std::string s = "Plummer sphere, N = " + std::to_string(p.n) + ", r_c = " + fixed(p.rc, 4) + ", γ = " +
                  gammaText(p.gamma) + ", seed " + std::to_string(p.seed) + ", " + kernelLabel(p.kernel);
  if (withMethod) s += "; " + methodLabel(p);
  if (!p.window.whole()) s += "; optima within N_n = " + fixed(p.window.lo, 4) + "–" + fixed(p.window.hi, 4) + " % of N";
  return s;
}

double percentOf(double count, std::size_t n) { return 100.0 * count / static_cast<double>(n); }

}  // namespace sphx::scenes
