// sphx study's outputs, assembled from the tasks' checkpoint files in task order (so they are the same
// bytes for any number of ranks and after --resume): results.csv, summary.csv, report.md/html, scaling.png.
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numeric>
#include <sstream>

#include "atomic_output.hpp"
#include "csv.hpp"
#include "image.hpp"
#include "optima_csv.hpp"
#include "render.hpp"
#include "report.hpp"
#include "sphx/cost.hpp"
#include "sphx/probes.hpp"
#include "sphx/stats.hpp"
#include "study.hpp"

namespace sphx::cli {

namespace {

namespace fs = std::filesystem;


struct Row {
  std::size_t task = 0;
  int shell = -1;
  double h = 0.0, eR = 0.0;
  double nn = 0.0;
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream ss(line);
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

double number(const std::string& s) { return s == "nan" ? std::nan("") : std::stod(s); }

struct Group {  // one (r_c, γ, kernel) combination and one shell: a curve against N
  std::string label;
  int shell = 0;
  std::map<std::size_t, std::vector<double>> nnBySeedMedian;  // N → per-seed medians of N_n at the optimum
  std::map<std::size_t, std::vector<double>> erBySeedMedian;  // N → per-seed medians of the minimum E_r
  std::map<std::uint64_t, std::vector<std::pair<double, double>>> perSeed;  // seed → (ln N, ln median N_n)
};

struct Fit {
  double slope = std::nan(""), intercept = std::nan(""), spread = std::nan("");  // spread: s.d. over seeds
  int seeds = 0;
};

Fit powerLaw(const Group& g) {
  Fit f;
  std::vector<double> xs, ys;
  for (const auto& [n, v] : g.nnBySeedMedian)
    for (const double y : v)
      if (y > 0.0) {
        xs.push_back(std::log(static_cast<double>(n)));
        ys.push_back(std::log(y));
      }
  if (g.nnBySeedMedian.size() < 2) return f;
  const double mx = std::accumulate(xs.begin(), xs.end(), 0.0) / static_cast<double>(xs.size());
  const double my = std::accumulate(ys.begin(), ys.end(), 0.0) / static_cast<double>(ys.size());
  double sxy = 0.0, sxx = 0.0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    sxy += (xs[i] - mx) * (ys[i] - my);
    sxx += (xs[i] - mx) * (xs[i] - mx);
  }
  f.slope = sxy / sxx;
  f.intercept = my - f.slope * mx;
  // The slope of each seed alone, and their spread: how much the exponent depends on the sample.
  std::vector<double> slopes;
  for (const auto& [seed, pts] : g.perSeed) {
    if (pts.size() < 2) continue;
    double ax = 0.0, ay = 0.0;
    for (const auto& [x, y] : pts) ax += x, ay += y;
    ax /= static_cast<double>(pts.size());
    ay /= static_cast<double>(pts.size());
    double a = 0.0, b = 0.0;
    for (const auto& [x, y] : pts) a += (x - ax) * (y - ay), b += (x - ax) * (x - ax);
    slopes.push_back(a / b);
  }
  f.seeds = static_cast<int>(slopes.size());
  if (slopes.size() >= 2) {
    const double m = std::accumulate(slopes.begin(), slopes.end(), 0.0) / static_cast<double>(slopes.size());
    double v = 0.0;
    for (const double s : slopes) v += (s - m) * (s - m);
    f.spread = std::sqrt(v / static_cast<double>(slopes.size() - 1));
  }
  return f;
}

// For labels and the report: up to 4 significant digits (0.25, 1.667, 12.5).
std::string shortNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

}  // namespace

void assembleStudy(const StudyConfig& c, const std::vector<Task>& tasks, const fs::path& dir, double seconds) {
  const bool byEmod = c.method == "emod-optimal";
  AtomicOutput results(dir / "results.csv");
  AtomicOutput summary(dir / "summary.csv");
  AtomicOutput md(dir / "report.md");
  AtomicOutput html(dir / "report.html");
  AtomicOutput png(dir / "scaling.png");
  results.stream() << taskColumns() << ',' << optimaHeader(KernelColumn::Omit) << '\n';
  // Column indices in a results row: 6 task columns, then the optima columns.
  constexpr std::size_t kShell = 7, kHEr = 10, kNnEr = 11, kErAtEr = 12, kHEmod = 17, kNnEmod = 18, kErAtEmod = 19;
  std::vector<std::vector<Row>> rows(tasks.size());
  for (const Task& t : tasks) {
    std::ifstream in(taskFile(dir, t));
    if (!fs::is_regular_file(taskFile(dir, t)) || !in)
      throw OutputError("task " + std::to_string(t.index) + " has no results in " + taskFile(dir, t).string());
    std::string line;
    while (std::getline(in, line)) {
      results.stream() << line << '\n';
      const std::vector<std::string> f = split(line);
      if (f.size() < kErAtEmod + 1) throw OutputError(taskFile(dir, t).string() + ": a row has too few columns");
      Row r;
      r.task = t.index;
      r.shell = std::stoi(f[kShell]);
      r.h = number(f[byEmod ? kHEmod : kHEr]);
      r.nn = number(f[byEmod ? kNnEmod : kNnEr]);
      r.eR = number(f[byEmod ? kErAtEmod : kErAtEr]);
      rows[t.index].push_back(r);
    }
    if (rows[t.index].empty()) throw OutputError(taskFile(dir, t).string() + " holds no rows");
  }
  // summary.csv: per task and shell, the median and the 10 % and 90 % quantiles.
  std::ostream& s = summary.stream();
  s << taskColumns() << ",shell,probes,method";
  for (const char* v : {"h", "n_ngb", "n_ngb_percent", "E_r"}) s << ',' << v << "_median," << v << "_p10," << v << "_p90";
  s << '\n';
  std::map<std::pair<std::string, int>, Group> groups;
  const std::vector<double> shells = ShellProbes{}.shells;
  for (const Task& t : tasks)
    for (int sh = 0; sh < static_cast<int>(shells.size()); ++sh) {
      std::vector<double> h, nn, nnPct, er;
      for (const Row& r : rows[t.index])
        if (r.shell == sh) {
          h.push_back(r.h);
          nn.push_back(r.nn);
          nnPct.push_back(100.0 * r.nn / static_cast<double>(t.n));
          er.push_back(r.eR);
        }
      if (h.empty()) continue;
      s << taskCells(t) << ',' << sh << ',' << h.size() << ',' << c.method;
      for (const auto* v : {&h, &nn, &nnPct, &er})
        s << ',' << formatNumber(median(*v)) << ',' << formatNumber(quantile(*v, 0.1)) << ','
          << formatNumber(quantile(*v, 0.9));
      s << '\n';
      const std::string label = "r_c = " + shortNumber(t.rc) + ", γ = " + shortNumber(t.gamma) + ", " + t.kernel;
      Group& g = groups[{label, sh}];
      g.label = label;
      g.shell = sh;
      g.nnBySeedMedian[t.n].push_back(median(nn));
      g.erBySeedMedian[t.n].push_back(median(er));
      g.perSeed[t.seed].push_back({std::log(static_cast<double>(t.n)), std::log(median(nn))});
    }

  // scaling.png: N_n at the optimum, N_n/N and the minimum E_r against N, per shell.
  scenes::Figure fig;
  fig.title = std::string("How the ") + (byEmod ? "E_mod" : "E_r") + "-optimal h scales with N";
  fig.rows = 1;
  fig.cols = 3;
  scenes::Panel pn, pf, pe;
  pn.title = "N_n at the optimum";
  pf.title = "N_n / N at the optimum (%)";
  pe.title = std::string("E_r at the optimum");
  for (scenes::Panel* p : {&pn, &pf, &pe}) {
    p->x.label = "N";
    p->x.log = true;
    p->y.log = true;
    p->legend = p == &pn;
    p->legendCorner = scenes::Corner::TopLeft;
  }
  pf.col = 1;
  pe.col = 2;
  pn.y.label = "N_n";
  pf.y.label = "N_n / N (%)";
  pe.y.label = "median E_r";
  const std::array<scenes::Colour, 3> colours = {scenes::Colour::Vermillion, scenes::Colour::Blue, scenes::Colour::Green};
  const std::array<const char*, 3> shellNames = {"r/r_c ≈ 0", "r/r_c ≈ 1", "r/r_c ≈ 2"};
  std::vector<std::vector<std::string>> fitRows;
  std::size_t nLo = SIZE_MAX, nHi = 0;
  for (const auto& [key, g] : groups) {
    const scenes::Colour col = colours[static_cast<std::size_t>(g.shell) % 3];
    const std::string name = std::string(shellNames[static_cast<std::size_t>(g.shell) % 3]) +
                             (groups.size() > 3 ? " (" + g.label + ")" : "");
    scenes::Series nnPts{name, scenes::Series::Kind::Points, {}, {}, col, scenes::Dash::Solid, 7.0F};
    scenes::Series fracPts{"", scenes::Series::Kind::Points, {}, {}, col, scenes::Dash::Solid, 7.0F};
    scenes::Series erLine{"", scenes::Series::Kind::Line, {}, {}, col, scenes::Dash::Solid, 2.0F};
    for (const auto& [n, v] : g.nnBySeedMedian) {
      nLo = std::min(nLo, n);
      nHi = std::max(nHi, n);
      for (const double y : v) {
        nnPts.x.push_back(static_cast<double>(n));
        nnPts.y.push_back(y);
        fracPts.x.push_back(static_cast<double>(n));
        fracPts.y.push_back(100.0 * y / static_cast<double>(n));
      }
      erLine.x.push_back(static_cast<double>(n));
      erLine.y.push_back(median(g.erBySeedMedian.at(n)));
    }
    const Fit f = powerLaw(g);
    if (std::isfinite(f.slope)) {
      scenes::Series fit{"", scenes::Series::Kind::Line, {}, {}, col, scenes::Dash::Dashed, 1.5F};
      scenes::Series fitFrac = fit;
      for (const auto& [n, v] : g.nnBySeedMedian) {
        const double y = std::exp(f.intercept + f.slope * std::log(static_cast<double>(n)));
        fit.x.push_back(static_cast<double>(n));
        fit.y.push_back(y);
        fitFrac.x.push_back(static_cast<double>(n));
        fitFrac.y.push_back(100.0 * y / static_cast<double>(n));
      }
      pn.series.push_back(std::move(fit));
      pf.series.push_back(std::move(fitFrac));
    }
    fitRows.push_back({g.label, shellNames[static_cast<std::size_t>(g.shell) % 3],
                       std::isfinite(f.slope) ? shortNumber(f.slope) : "—",
                       std::isfinite(f.spread) ? "± " + shortNumber(f.spread) + " (" + std::to_string(f.seeds) + " seeds)" : "—",
                       std::isfinite(f.slope) ? shortNumber(f.slope - 1.0) : "—"});
    pn.series.push_back(std::move(nnPts));
    pf.series.push_back(std::move(fracPts));
    pe.series.push_back(std::move(erLine));
  }
  if (nHi > nLo) {
    // The bias–variance expectation N_n ∝ N^(2/3), through the middle shell's first point; and 10 %.
    double y0 = 0.0;
    for (const auto& [key, g] : groups)
      if (g.shell == 1 && y0 == 0.0 && !g.nnBySeedMedian.empty()) y0 = median(g.nnBySeedMedian.begin()->second);
    if (y0 > 0.0) {
      scenes::Series expect{"∝ N^(2/3)", scenes::Series::Kind::Line, {}, {}, scenes::Colour::Grey, scenes::Dash::Dotted, 2.0F};
      for (const std::size_t n : {nLo, nHi}) {
        expect.x.push_back(static_cast<double>(n));
        expect.y.push_back(y0 * std::pow(static_cast<double>(n) / static_cast<double>(nLo), 2.0 / 3.0));
      }
      pn.series.push_back(expect);
    }
    scenes::Series ten{"", scenes::Series::Kind::Line, {static_cast<double>(nLo), static_cast<double>(nHi)}, {10.0, 10.0},
                       scenes::Colour::Black, scenes::Dash::Dotted, 1.5F};
    pf.series.push_back(std::move(ten));
  }
  fig.panels = {std::move(pn), std::move(pf), std::move(pe)};
  fig.footnote = "Plummer sphere, " + std::to_string(c.seeds.size()) + " seed(s) per N, " + std::to_string(c.perShell) +
                 " probes per shell, " + std::to_string(c.hValues) + " h values; points: per-seed medians over a "
                 "shell's probes; dashed: least-squares power law; dotted: N^(2/3) and 10 % of N.";
  const scenes::Image img = scenes::renderFigure(fig, 1500, 560);
  const std::vector<std::uint8_t> bytes = scenes::encodePng(img);
  png.stream().write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));

  // The report: what was run, the fitted exponents, and whether "about 10 % of N" holds.
  Report rep("sphx study: how the optimal h scales with N");
  rep.paragraph(std::to_string(tasks.size()) + " tasks (N = " + [&] {
    std::string t;
    for (const std::size_t n : c.n) t += (t.empty() ? "" : ", ") + std::to_string(n);
    return t;
  }() + "; " + std::to_string(c.seeds.size()) + " seed(s); " + std::to_string(c.rc.size()) + " r_c; " +
                std::to_string(c.gamma.size()) + " γ; kernel " + [&] {
    std::string k;
    for (const std::string& name : c.kernel) k += (k.empty() ? "" : ", ") + name;
    return k;
  }() + "), " + std::to_string(c.perShell) +
                " probes per shell, the " + (byEmod ? "E_mod" : "E_r") + "-optimal h of each probe (global optimum" +
                (c.window == "0:100" ? "" : " within N_n " + c.window + " % of N") + "). Computed in " +
                formatSeconds(seconds) + " of this run (resumed tasks not counted).");
  rep.image("scaling.png", "N_n, N_n/N and E_r at the optimum against N");
  rep.heading("Power law N_n ∝ N^b at the optimum");
  rep.table({"combination", "shell", "b (all seeds)", "spread of b over seeds", "b − 1 (N_n/N ∝ N^(b−1))"}, fitRows);
  rep.paragraph("A bias–variance argument for the gradient (bias ∝ h², noise ∝ h^(−5/2) N^(−1/2)) gives h_opt ∝ "
                "N^(−1/9) and N_n ∝ N^(2/3), so b = 2/3 and N_n/N ∝ N^(−1/3).");
  rep.heading("Does the paper's \"about 10 % of N\" hold?");
  std::vector<std::vector<std::string>> tenRows;
  for (const auto& [key, g] : groups)
    for (const auto& [n, v] : g.nnBySeedMedian) {
      const double f = 100.0 * median(v) / static_cast<double>(n);
      tenRows.push_back({g.label, shellNames[static_cast<std::size_t>(g.shell) % 3], std::to_string(n), shortNumber(f),
                         f >= 5.0 && f <= 20.0 ? "yes (5–20 %)" : "no"});
    }
  rep.table({"combination", "shell", "N", "median N_n/N (%)", "within a factor 2 of 10 %"}, tenRows);
  md.stream() << rep.markdown();
  html.stream() << rep.html();
  results.commit();
  summary.commit();
  png.commit();
  md.commit();
  html.commit();
}


}  // namespace sphx::cli
