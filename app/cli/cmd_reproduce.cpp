// sphx reproduce: the paper end to end in one command. It renders figs 1-13 and error-vs-time with
// the paper's parameters, measures the quantitative claims over several seeds, and writes
// claims.csv, report.md and report.html. Everything is written into a private folder inside DIR
// and renamed into place at the end, so an interrupted run (SIGINT) changes nothing and a second run
// replaces each file atomically.
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include "atomic_output.hpp"
#include "commands.hpp"
#include "options.hpp"
#include "progress.hpp"
#include "presets.hpp"
#include "render.hpp"
#include "report.hpp"
#include "reproduce_claims.hpp"
#include "reproduce_kernels.hpp"
#include "scene.hpp"
#include "sphx/errors.hpp"
#include "sphx/stability.hpp"

namespace sphx::cli {

namespace {

namespace fs = std::filesystem;

std::atomic<bool> g_interrupted{false};
extern "C" void onInterrupt(int) { g_interrupted = true; }

struct ReproduceArgs {
  std::string out;
  bool quick = false;
  std::size_t seeds = 0, n = 0;
  std::string window = "0:100", emodChoice = "nearest-er";
  std::string kernel;
  RunOptions run;
};

struct Part {
  std::string name;
  double seconds;
};

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (const char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string cpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

std::string instructionSets() {
  std::string s;
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) s += "AVX-512F ";
  if (__builtin_cpu_supports("avx2")) s += "AVX2 ";
  if (__builtin_cpu_supports("fma")) s += "FMA ";
  if (__builtin_cpu_supports("sse4.2")) s += "SSE4.2 ";
  return s.empty() ? "x86-64 baseline" : s.substr(0, s.size() - 1);
}

void writeFile(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
  if (!out.flush()) throw OutputError("cannot write " + p.string());
}

// A table cell: the number, or a dash where it does not apply (NaN).
std::string orDash(double v) {
  if (std::isnan(v)) return "—";
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

void checkInterrupt() {
  if (g_interrupted) throw std::runtime_error("interrupted");
}

void runReproduce(const ReproduceArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  ClaimsConfig cfg;
  cfg.n = a.n > 0 ? a.n : (a.quick ? 3000 : 10000);
  const std::size_t nSeeds = a.seeds > 0 ? a.seeds : (a.quick ? 2 : 5);
  cfg.seeds.clear();
  for (std::size_t i = 1; i <= nSeeds; ++i) cfg.seeds.push_back(i);
  cfg.hValues = a.quick ? 100 : 200;
  cfg.repeat = a.quick ? 1 : 3;
  cfg.optimum = optimumOptions(a.window, a.emodChoice);
  cfg.kernel = kernelOption(a.kernel);

  // The folder: created if needed, and proven writable before any work.
  const fs::path dir(a.out);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir)) throw OutputError("cannot write to " + dir.string() + ": it is not a folder that can be made");
  const fs::path work = dir / (".sphx-reproduce." + std::to_string(::getpid()));
  fs::remove_all(work, ec);
  if (!fs::create_directory(work, ec) || ::access(work.c_str(), W_OK) != 0)
    throw OutputError("cannot write to " + dir.string() + ": " + (ec ? ec.message() : std::string("permission denied")));
  struct Cleanup {
    fs::path p;
    ~Cleanup() {
      std::error_code e;
      fs::remove_all(p, e);
    }
  } cleanup{work};
  struct sigaction sa {};
  sa.sa_handler = onInterrupt;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  try {
    std::vector<Part> parts;
    std::vector<std::pair<std::string, std::string>> figures;  // file, title
    const std::string display = scenes::ensureDisplay();
    const int totalFigures = 14;
    scenes::Workbench bench;
    ProgressMeter meter("sphx reproduce", a.run.quiet);
    const RunOptions run = a.run;
    const scenes::Control control =
        meterControl(meter, [run] { return run.limit(); }, [] { return g_interrupted.load(); });
    for (int i = 1; i <= totalFigures; ++i) {
      checkInterrupt();
      const auto tf = std::chrono::steady_clock::now();
      scenes::Preset p;
      std::string file;
      if (i <= 13) {
        p = scenes::loadPreset("fig" + std::to_string(i));
        char name[32];
        std::snprintf(name, sizeof name, "fig%02d.png", i);
        file = name;
      } else {
        p.scene = "error-vs-time";
        p.title = "Error against run time of the whole-field evaluation";
        p.params.repeat = cfg.repeat;
        file = "error-vs-time.png";
      }
      p.params.n = cfg.n;
      p.params.hValues = cfg.hValues;
      p.params.window = cfg.optimum.window;
      p.params.emodChoice = cfg.optimum.modulus;
      p.params.kernel = cfg.kernel;
      char step[64];
      std::snprintf(step, sizeof step, "[%2d/%d] %s", i, totalFigures, file.c_str());
      meter.setContext(step);
      const auto r = scenes::runScene(*scenes::makeScene(p.scene), p.params, bench, p.title, control);
      scenes::writePng(work / file, scenes::renderFigure(r.figure, 1200, 800));
      figures.emplace_back(file, r.figure.title);
      parts.push_back({file, since(tf)});
      meter.note(std::string(step) + " (" + p.scene + ") " + formatSeconds(parts.back().seconds));
    }
    const auto tc = std::chrono::steady_clock::now();
    const ClaimsResult claims = measureClaims(
        cfg,
        [&meter](int step, int total, const std::string& what) {
          char head[32];
          std::snprintf(head, sizeof head, "[%2d/%d] ", step, total);
          meter.note(head + what);
          meter.setContext(head + what);
        },
        [] { return g_interrupted.load(); }, control);
    meter.setContext("");
    parts.push_back({"claims over " + std::to_string(cfg.seeds.size()) + " seeds", since(tc)});
    checkInterrupt();

    // Every kernel: its optimum at the shell probes and its fixed-count single kernels, timed.
    const auto tk = std::chrono::steady_clock::now();
    const KernelComparison kernels = measureKernels(
        cfg, [&meter](const std::string& what) { meter.note(what); }, [] { return g_interrupted.load(); });
    writeFile(work / "kernels.csv", kernelsCsv(kernels));
    parts.push_back({"kernels (" + std::to_string(kKernelKinds.size()) + ")", since(tk)});
    checkInterrupt();

    // Stiff and extreme cases: finiteness, double against long double, the condition at the centre.
    const auto ts = std::chrono::steady_clock::now();
    std::vector<StabilityCase> grid = stabilityGrid(a.quick);
    for (StabilityCase& c : grid) c.kernel = cfg.kernel;
    std::vector<StabilityResult> stability;
    for (std::size_t i = 0; i < grid.size(); ++i) {
      checkInterrupt();
      char head[32];
      std::snprintf(head, sizeof head, "[%2zu/%zu] ", i + 1, grid.size());
      meter.note(head + ("stability: " + grid[i].name));
      stability.push_back(runStabilityCase(grid[i]));
    }
    parts.push_back({"stability grid (" + std::to_string(grid.size()) + " cases)", since(ts)});
    auto digitsSaved = [](const StabilityResult& r) {
      return r.worstRelCompensated > 0 && r.worstRelNaive > 0 ? std::log10(r.worstRelNaive / r.worstRelCompensated) : 0.0;
    };
    {
      std::ostringstream st;
      st << "case,n,rc,gamma,h_over_rc,all_finite_or_flagged,worst_rel_estimator,worst_rel_naive,worst_rel_compensated,"
            "digits_saved_by_compensation,centre_condition,sph_over_exact_at_rc,centre_flags\n";
      char line[512];
      for (const StabilityResult& r : stability) {
        std::snprintf(line, sizeof line, ",%zu,%.17g,%.17g,%.17g,%s,%.3e,%.3e,%.3e,%.2f,%.4g,%.4g,%s\n", r.c.n, r.c.rc,
                      r.c.gamma, r.c.hOverRc, r.allFiniteOrFlagged ? "yes" : "no", r.worstRelEstimator, r.worstRelNaive,
                      r.worstRelCompensated, digitsSaved(r), r.centreCondition, r.limitRatio,
                      errorFlagNames(r.probes.front().flags).c_str());
        st << csvField(r.c.name) << line;
      }
      writeFile(work / "stability.csv", st.str());
    }

    std::ostringstream csv;
    csv << "id,claim,measured,verdict,definition\n";
    for (const Claim& c : claims.claims)
      csv << csvField(c.id) << ',' << csvField(c.claim) << ',' << csvField(c.measured) << ',' << csvField(c.verdict) << ','
          << csvField(c.definition) << '\n';
    writeFile(work / "claims.csv", csv.str());

    const double total = since(t0);
    auto fmt = [](const char* f, double v) {
      char b[64];
      std::snprintf(b, sizeof b, f, v);
      return std::string(b);
    };
    Report rep("sphx reproduce: Capuzzo-Dolcetta & Di Lisio, Force Error Optimization in SPH");
    rep.heading("Parameters");
    rep.table({"parameter", "value"},
              {{"mode", a.quick ? "quick" : "full"},
               {"N", std::to_string(cfg.n)},
               {"seeds", std::to_string(cfg.seeds.size()) + " (1 … " + std::to_string(cfg.seeds.size()) + ")"},
               {"r_c", "0.25, 0.5, 1"},
               {"γ", "5/3 (figs 1-2 also 7/5 and 2)"},
               {"kernel", kernelName(cfg.kernel) + " (" + scenes::kernelLabel(cfg.kernel) +
                              "; the figures, every claim and the stiff cases)"},
               {"probes", std::to_string(cfg.perShell) + " per shell r/r_c = 0, 1, 2; 100 spread in radius (figs 1-2)"},
               {"h grid", std::to_string(cfg.hValues) +
                              " values from ~1 neighbour to 50 % of N, extended until every minimum is interior"},
               {"timed repeats", std::to_string(cfg.repeat) + " (medians)"}});
    rep.heading("Machine");
    rep.paragraph(std::to_string(std::thread::hardware_concurrency()) + " hardware threads, " +
                  std::to_string(claims.threads) + " OpenMP threads; " + cpuModel() + "; " + instructionSets() +
                  "; rendering on " + display + ".");
    rep.heading("Claims");
    std::vector<std::vector<std::string>> claimRows;
    for (const Claim& c : claims.claims) claimRows.push_back({c.claim, c.measured, c.verdict, c.definition});
    rep.table({"claim", "measured", "verdict", "optimum used"}, claimRows);
    rep.heading("Error against run time (seed 1, r_c = 0.25, errors over the shell probes)");
    std::vector<std::vector<std::string>> costRows;
    for (const MethodCost& m : claims.costs)
      costRows.push_back({m.method, orDash(m.neighbourPercent), orDash(m.ratio), fmt("%.4g", m.medianS),
                          std::to_string(m.pairs), fmt("%.3g", m.eRMedian), fmt("%.3g", m.eRP90), fmt("%.3g", m.eDirMedian),
                          fmt("%.3g", m.eDirP90), fmt("%.3g", m.eModMedian), fmt("%.3g", m.eModP90)});
    rep.table({"method", "N_n(h_mod) %", "k", "median time (s)", "pairs", "E_r median", "E_r p90", "E_dir median",
               "E_dir p90", "E_mod median", "E_mod p90"},
              costRows);
    rep.image("error-vs-time.png", "error against run time");
    addKernelSection(rep, kernels);
    rep.heading("Figures");
    for (const auto& [file, title] : figures) {
      rep.heading(title, 3);
      rep.image(file, title);
    }
    rep.heading("Stiff and extreme cases");
    rep.paragraph("Each case evaluates eq. (3) at the particle nearest the centre, the one nearest r = r_c and the "
                  "outermost, with one h = (h/r_c)·r_c for all, and recomputes the same sums in long double. rel is the "
                  "worst |double − long double| / |long double| over the three (the estimator as it runs, a plain double "
                  "sum, a Neumaier-compensated one); κ is Σ|terms| / |Σ terms| at the centre, where the exact field "
                  "vanishes and the terms cancel; the last but one column is |SPH| / |exact| at r ≈ r_c, which eq. (8) "
                  "sends to 0 as h → ∞ (for γ > 1/3, as the analytic h^(1−3γ) says; the paper states γ > 2/3).");
    std::vector<std::vector<std::string>> stabRows;
    for (const StabilityResult& r : stability)
      stabRows.push_back({r.c.name, std::to_string(r.c.n), fmt("%g", r.c.hOverRc), r.allFiniteOrFlagged ? "yes" : "NO",
                          fmt("%.2e", r.worstRelEstimator), fmt("%.2e", r.worstRelNaive), fmt("%.2e", r.worstRelCompensated),
                          fmt("%.2f", digitsSaved(r)), fmt("%.3g", r.centreCondition), fmt("%.3g", r.limitRatio),
                          errorFlagNames(r.probes.front().flags)});
    rep.table({"case", "N", "h/r_c", "finite or flagged", "rel estimator", "rel plain", "rel compensated",
               "digits saved", "κ centre", "SPH/exact at r_c", "centre flags"},
              stabRows);
    rep.heading("Wall time");
    std::vector<std::vector<std::string>> timeRows;
    for (const Part& p : parts) timeRows.push_back({p.name, fmt("%.1f", p.seconds)});
    timeRows.push_back({"total", fmt("%.1f", total)});
    rep.table({"part", "s"}, timeRows);
    writeFile(work / "report.md", rep.markdown());
    writeFile(work / "report.html", rep.html());
    checkInterrupt();

    // Into place: figures and claims first, the reports last; each rename replaces one file atomically.
    std::vector<std::string> order;
    for (const auto& [file, title] : figures) order.push_back(file);
    for (const char* f : {"claims.csv", "kernels.csv", "stability.csv", "report.md", "report.html"}) order.emplace_back(f);
    for (const std::string& f : order) {
      fs::rename(work / f, dir / f, ec);
      if (ec) throw OutputError("cannot move " + f + " into " + dir.string() + ": " + ec.message());
    }
    std::fprintf(stderr, "sphx reproduce: done in %.1f s; report in %s\n", total, (dir / "report.html").c_str());
  } catch (const std::exception& e) {  // runtime errors, and Cancelled from a stage that saw the interrupt
    if (g_interrupted) throw std::runtime_error("interrupted: nothing in " + dir.string() + " was changed");
    throw;
  }
}

}  // namespace

void addReproduceCommand(CLI::App& app) {
  auto args = std::make_shared<ReproduceArgs>();
  CLI::App* cmd = app.add_subcommand("reproduce", "Regenerate the paper's figures and claims, with a report");
  cmd->add_option("--out", args->out, "Folder for fig01.png … fig13.png, error-vs-time.png, claims.csv and the report")
      ->required();
  cmd->add_flag("--quick", args->quick, "Fewer seeds and a smaller N (about a minute)");
  cmd->add_option("--seeds", args->seeds, "Number of seeds (default 5, quick 2)")->check(CLI::Range(1, 50));
  cmd->add_option("--N", args->n, "Particles (default 10000, quick 3000)")->check(CLI::Range(1000, 200000));
  addOptimumOptions(*cmd, args->window, args->emodChoice);
  addKernelOption(*cmd, args->kernel);
  addRunOptions(*cmd, args->run);
  cmd->callback([args] { runReproduce(*args); });
}

}  // namespace sphx::cli
