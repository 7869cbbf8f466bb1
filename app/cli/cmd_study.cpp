// sphx study: a grid of (N, seed, r_c, γ, kernel) tasks, each a sample, a sweep and its optima; on this
// machine, or spread over the ranks of an MPI launch (mpirun -np K sphx study …). Each finished task is
// checkpointed atomically in DIR/tasks/, and results.csv, summary.csv, the report and scaling.png are
// assembled from those files in task order, so they are the same bytes for any K and after --resume.
// The C API only: OpenMPI's deprecated C++ bindings would need libmpi_cxx.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <numeric>
#include <set>
#include <sstream>

#include "atomic_output.hpp"
#include "commands.hpp"
#include "csv.hpp"
#include "optima_csv.hpp"
#include "options.hpp"
#include "progress.hpp"
#include "render.hpp"
#include "report.hpp"
#include "image.hpp"
#include "sphx/stats.hpp"
#include "sphx/study.hpp"

namespace sphx::cli {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

struct StudyConfig {
  std::vector<std::size_t> n;
  std::vector<std::uint64_t> seeds;
  std::vector<double> rc, gamma;
  std::vector<std::string> kernel{"m4"};
  std::size_t perShell = 30;
  std::size_t hValues = 200;
  std::string window = "0:100";
  std::string emodChoice = "nearest-er";
  std::string method = "er-optimal";  // which optimum the scaling figure follows: er-optimal or emod-optimal
};

struct Task {
  std::size_t index = 0;
  std::size_t n = 0;
  std::uint64_t seed = 1;
  double rc = 0.25, gamma = 5.0 / 3.0;
  std::string kernel = "m4";
};

[[noreturn]] void bad(const std::string& file, const std::string& key, const std::string& what) {
  throw UsageError(file + ": '" + key + "' " + what);
}

// A number or a list of numbers; gamma and r_c may be fractions written as strings ("5/3").
std::vector<double> reals(const json& v, const std::string& file, const std::string& key) {
  std::vector<double> out;
  for (const json& e : v.is_array() ? v : json::array({v})) {
    double x = 0.0;
    if (e.is_number()) x = e.get<double>();
    else if (e.is_string()) {
      try {
        x = parseReal(e.get<std::string>());
      } catch (const UsageError&) {
        bad(file, key, "holds '" + e.get<std::string>() + "', not a number");
      }
    } else bad(file, key, "must be a number, a fraction \"5/3\" or a list of them");
    if (!(x > 0.0) || !std::isfinite(x)) bad(file, key, "values must be finite and > 0");
    out.push_back(x);
  }
  if (out.empty()) bad(file, key, "is an empty list");
  return out;
}

std::vector<std::uint64_t> wholes(const json& v, const std::string& file, const std::string& key, std::uint64_t lo,
                                  std::uint64_t hi) {
  std::vector<std::uint64_t> out;
  for (const json& e : v.is_array() ? v : json::array({v})) {
    if (!e.is_number_integer() || e.get<long long>() < static_cast<long long>(lo) ||
        e.get<unsigned long long>() > hi)
      bad(file, key, "must hold whole numbers in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    out.push_back(e.get<std::uint64_t>());
  }
  if (out.empty()) bad(file, key, "is an empty list");
  return out;
}

StudyConfig readConfig(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file + ": cannot be read");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw InputError(file + ": not JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw UsageError(file + ": the config must be a JSON object");
  StudyConfig c;
  for (const char* required : {"N", "seeds", "rc", "gamma"})
    if (!j.contains(required)) bad(file, required, "is missing (the grid needs N, seeds, rc and gamma)");
  for (const auto& [key, v] : j.items()) {
    if (key == "N") {
      for (const std::uint64_t x : wholes(v, file, key, 3, 100000000)) c.n.push_back(x);
    } else if (key == "seeds") {
      // A count k means the seeds 1 … k; a list names them.
      if (v.is_number_integer()) {
        const std::uint64_t k = wholes(v, file, key, 1, 100000).front();
        for (std::uint64_t s = 1; s <= k; ++s) c.seeds.push_back(s);
      } else {
        c.seeds = wholes(v, file, key, 0, UINT64_MAX);
      }
    } else if (key == "rc") c.rc = reals(v, file, key);
    else if (key == "gamma") c.gamma = reals(v, file, key);
    else if (key == "kernel") {
      c.kernel.clear();
      for (const json& e : v.is_array() ? v : json::array({v})) {
        if (!e.is_string() || e.get<std::string>() != "m4") bad(file, key, "must name kernels among: m4");
        c.kernel.push_back(e.get<std::string>());
      }
    } else if (key == "probes_per_shell") c.perShell = wholes(v, file, key, 1, 100000).front();
    else if (key == "h_values") c.hValues = wholes(v, file, key, 2, 100000).front();
    else if (key == "nn_window") {
      if (!v.is_string()) bad(file, key, "must be a string \"LO:HI\" (% of N)");
      c.window = v.get<std::string>();
      optimumOptions(c.window, c.emodChoice);  // UsageError for a bad window
    } else if (key == "method") {
      if (v != "er-optimal" && v != "emod-optimal") bad(file, key, "must be \"er-optimal\" or \"emod-optimal\"");
      c.method = v.get<std::string>();
    } else {
      bad(file, key, "is not a study key (N, seeds, rc, gamma, kernel, probes_per_shell, h_values, nn_window, method)");
    }
  }
  for (const std::size_t n : c.n)
    if (c.perShell > n) bad(file, "probes_per_shell", "is more than the " + std::to_string(n) + " particles of a task");
  return c;
}

std::vector<Task> tasksOf(const StudyConfig& c) {
  std::vector<Task> out;
  for (const std::size_t n : c.n)
    for (const double rc : c.rc)
      for (const double g : c.gamma)
        for (const std::string& k : c.kernel)
          for (const std::uint64_t s : c.seeds) out.push_back({out.size(), n, s, rc, g, k});
  return out;
}

std::string taskColumns() { return "task,N,seed,rc,gamma,kernel"; }
std::string taskCells(const Task& t) {
  return std::to_string(t.index) + ',' + std::to_string(t.n) + ',' + std::to_string(t.seed) + ',' + formatNumber(t.rc) +
         ',' + formatNumber(t.gamma) + ',' + t.kernel;
}
fs::path taskFile(const fs::path& dir, const Task& t) {
  char name[32];
  std::snprintf(name, sizeof name, "task-%06zu.csv", t.index);
  return dir / "tasks" / name;
}

// The normalised config: a resumed run must be the same study.
std::string configText(const StudyConfig& c) {
  json j = {{"N", c.n},           {"seeds", c.seeds},         {"rc", c.rc},     {"gamma", c.gamma},
            {"kernel", c.kernel}, {"probes_per_shell", c.perShell}, {"h_values", c.hValues},
            {"nn_window", c.window}, {"method", c.method}};
  return j.dump(2) + "\n";
}

// One task: sample, sweep, optima; its rows written whole to its checkpoint file.
void runTask(const StudyConfig& c, const Task& t, const fs::path& dir, const RunOptions& run, const WorkControl& control) {
  StudyParams p;
  p.n = t.n;
  p.seed = t.seed;
  p.rc = t.rc;
  p.gamma = t.gamma;
  p.hValues = c.hValues;
  p.probes = ShellProbes{c.perShell};
  p.optimum = optimumOptions(c.window, c.emodChoice);
  Study study(p);
  study.setControl(control);
  study.setMemoryLimit([run] { return run.limit(); });
  AtomicOutput out(taskFile(dir, t));
  const auto& optima = study.optima();
  for (std::size_t q = 0; q < optima.size(); ++q) {
    out.stream() << taskCells(t) << ',';
    writeOptimaRow(out.stream(), study, q);
    out.stream() << '\n';
  }
  out.commit();
}

// ---- assembly: the task files in task order -------------------------------------------------------------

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
std::string pct(double v) { return shortNumber(v); }

void assemble(const StudyConfig& c, const std::vector<Task>& tasks, const fs::path& dir, double seconds) {
  const bool byEmod = c.method == "emod-optimal";
  AtomicOutput results(dir / "results.csv");
  AtomicOutput summary(dir / "summary.csv");
  AtomicOutput md(dir / "report.md");
  AtomicOutput html(dir / "report.html");
  AtomicOutput png(dir / "scaling.png");
  results.stream() << taskColumns() << ',' << optimaHeader() << '\n';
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
                       std::isfinite(f.slope) ? pct(f.slope) : "—",
                       std::isfinite(f.spread) ? "± " + pct(f.spread) + " (" + std::to_string(f.seeds) + " seeds)" : "—",
                       std::isfinite(f.slope) ? pct(f.slope - 1.0) : "—"});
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
                std::to_string(c.gamma.size()) + " γ; kernel " + c.kernel.front() + "), " + std::to_string(c.perShell) +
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
      tenRows.push_back({g.label, shellNames[static_cast<std::size_t>(g.shell) % 3], std::to_string(n), pct(f),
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

// ---- the run ------------------------------------------------------------------------------------------

struct StudyArgs {
  std::string config, out;
  bool resume = false;
  RunOptions run;
};

// MPI only under a launcher (mpirun sets these); a plain `sphx study` never touches MPI.
bool underMpiLauncher() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}

struct Mpi {
  bool on = false;
  int rank = 0, size = 1;
  Mpi() {
    if (!underMpiLauncher()) return;
    int inited = 0;
    MPI_Initialized(&inited);
    if (inited == 0) MPI_Init(nullptr, nullptr);
    on = true;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
  }
  ~Mpi() {
    if (on) MPI_Finalize();
  }
  // Every rank's flag, or-ed: one failing rank ends the run everywhere.
  bool anyFailed(bool failed) const {
    if (!on) return failed;
    int mine = failed ? 1 : 0, any = 0;
    MPI_Allreduce(&mine, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    return any != 0;
  }
  Mpi(const Mpi&) = delete;
  Mpi& operator=(const Mpi&) = delete;
};

void runStudy(const StudyArgs& a) {
  Mpi mpi;
  const StudyConfig c = readConfig(a.config);  // every rank reads it; a bad config fails before any work
  const std::vector<Task> tasks = tasksOf(c);
  const fs::path dir(a.out);
  const std::string cfg = configText(c);
  std::exception_ptr error;
  if (mpi.rank == 0) {
    try {
      std::error_code ec;
      fs::create_directories(dir / "tasks", ec);
      if (ec) throw OutputError("cannot create " + (dir / "tasks").string() + ": " + ec.message());
      const fs::path stored = dir / "config.json";
      if (fs::exists(stored)) {
        std::ifstream in(stored);
        std::stringstream ss;
        ss << in.rdbuf();
        if (!a.resume) throw UsageError(a.out + " holds an earlier study: give --resume to finish it, or another --out");
        if (ss.str() != cfg) throw UsageError("--resume: " + a.config + " is not the study in " + stored.string());
      } else {
        AtomicOutput out(stored);
        out.stream() << cfg;
        out.commit();
      }
    } catch (...) {
      error = std::current_exception();
    }
  }
  if (mpi.anyFailed(error != nullptr)) {
    if (error) std::rethrow_exception(error);  // rank 0 says why; the others stop with it
    throw OutputError("rank 0 could not prepare " + a.out);
  }
  // My share: every K-th task not already checkpointed.
  std::vector<Task> mine;
  for (const Task& t : tasks)
    if (static_cast<int>(t.index % static_cast<std::size_t>(mpi.size)) == mpi.rank && !fs::is_regular_file(taskFile(dir, t)))
      mine.push_back(t);
  ProgressMeter meter(mpi.on ? "sphx study (rank " + std::to_string(mpi.rank) + ")" : std::string("sphx study"),
                      a.run.quiet);
  std::vector<PlannedStage> plan;
  for (const Task& t : mine) {
    // The sweep's estimate from its size alone (a grid of hValues over an octave-scaled range).
    const double cost = 2.9e-9 * static_cast<double>(t.n) * static_cast<double>(t.n) / omp_get_max_threads() +
                        1e-6 * static_cast<double>(t.n);
    plan.push_back({"task " + std::to_string(t.index), cost});
  }
  meter.plan(plan);
  meter.note(std::to_string(mine.size()) + " of " + std::to_string(tasks.size()) + " tasks to run here" +
             (tasks.size() - mine.size() > 0 && mpi.size == 1 ? " (the others are done)" : ""));
  const auto t0 = std::chrono::steady_clock::now();
  try {
    for (const Task& t : mine) {
      const ProgressSink sink = meter.sink();
      const std::string stage = "task " + std::to_string(t.index);
      runTask(c, t, dir, a.run, WorkControl{{}, [&](std::string_view, double f) {
                                              if (sink) sink(stage, f);
                                            }});
      if (sink) sink(stage, 1.0);
    }
  } catch (...) {
    error = std::current_exception();
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (mpi.anyFailed(error != nullptr)) {
    if (error) std::rethrow_exception(error);
    throw OutputError("another rank's task failed; the tasks finished so far are kept in " + (dir / "tasks").string() +
                      " (--resume finishes them)");
  }
  meter.finish();
  if (mpi.rank == 0) assemble(c, tasks, dir, seconds);
  if (mpi.rank == 0 && !a.run.quiet)
    std::cerr << "sphx study: " << (dir / "results.csv").string() << ", summary.csv, report.md, report.html, scaling.png\n";
}

}  // namespace

void addStudyCommand(CLI::App& app) {
  auto args = std::make_shared<StudyArgs>();
  CLI::App* cmd = app.add_subcommand(
      "study", "a grid of (N, seed, r_c, gamma) sweeps and how the optimal h scales with N; on this machine or over "
               "the ranks of mpirun -np K");
  cmd->add_option("--config", args->config,
                  "JSON grid: N, seeds (a count or a list), rc, gamma (numbers, fractions \"5/3\" or lists), "
                  "kernel, probes_per_shell, h_values, nn_window, method (er-optimal or emod-optimal)")
      ->required();
  cmd->add_option("--out", args->out, "output directory: results.csv, summary.csv, report.md/html, scaling.png")
      ->required();
  cmd->add_flag("--resume", args->resume, "finish an interrupted study in --out (its checkpointed tasks are kept)");
  addRunOptions(*cmd, args->run);
  cmd->callback([args] { runStudy(*args); });
}

}  // namespace sphx::cli
