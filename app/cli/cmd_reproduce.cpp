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
#include "presets.hpp"
#include "render.hpp"
#include "reproduce_claims.hpp"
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

std::string html(const std::string& s) {
  std::string o;
  for (const char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else o += c;
  }
  return o;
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
      std::fprintf(stderr, "sphx reproduce: [%2d/%d] %s (%s) …", i, totalFigures, file.c_str(), p.scene.c_str());
      const auto r = scenes::runScene(*scenes::makeScene(p.scene), p.params, bench, p.title);
      const auto bytes = scenes::encodePng(scenes::renderFigure(r.figure, 1200, 800));
      writeFile(work / file, std::string(bytes.begin(), bytes.end()));
      figures.emplace_back(file, r.figure.title);
      parts.push_back({file, since(tf)});
      std::fprintf(stderr, " %.1f s\n", parts.back().seconds);
    }
    const auto tc = std::chrono::steady_clock::now();
    const ClaimsResult claims = measureClaims(
        cfg,
        [](int step, int total, const std::string& what) {
          std::fprintf(stderr, "sphx reproduce: [%2d/%d] %s\n", step, total, what.c_str());
        },
        [] { return g_interrupted.load(); });
    parts.push_back({"claims over " + std::to_string(cfg.seeds.size()) + " seeds", since(tc)});
    checkInterrupt();

    // Stiff and extreme cases: finiteness, double against long double, the condition at the centre.
    const auto ts = std::chrono::steady_clock::now();
    const std::vector<StabilityCase> grid = stabilityGrid(a.quick);
    std::vector<StabilityResult> stability;
    for (std::size_t i = 0; i < grid.size(); ++i) {
      checkInterrupt();
      std::fprintf(stderr, "sphx reproduce: [%2zu/%zu] stability: %s\n", i + 1, grid.size(), grid[i].name.c_str());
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
    csv << "id,claim,measured,verdict\n";
    for (const Claim& c : claims.claims)
      csv << csvField(c.id) << ',' << csvField(c.claim) << ',' << csvField(c.measured) << ',' << csvField(c.verdict) << '\n';
    writeFile(work / "claims.csv", csv.str());

    const double total = since(t0);
    std::ostringstream md, ht;
    md << "# sphx reproduce: Capuzzo-Dolcetta & Di Lisio, Force Error Optimization in SPH\n\n";
    md << "## Parameters\n\n| | |\n| --- | --- |\n| mode | " << (a.quick ? "quick" : "full") << " |\n| N | " << cfg.n
       << " |\n| seeds | " << cfg.seeds.size() << " (1 … " << cfg.seeds.size() << ") |\n| r_c | 0.25, 0.5, 1 |\n"
       << "| γ | 5/3 (figs 1-2 also 7/5 and 2) |\n| probes | " << cfg.perShell
       << " per shell r/r_c = 0, 1, 2; 100 spread in radius (figs 1-2) |\n| h grid | " << cfg.hValues
       << " values from ~1 neighbour to 50 % of N, extended until every minimum is interior |\n| timed repeats | "
       << cfg.repeat << " (medians) |\n\n";
    md << "## Machine\n\n" << std::thread::hardware_concurrency() << " hardware threads, " << claims.threads
       << " OpenMP threads; " << cpuModel() << "; " << instructionSets() << "; rendering on " << display << ".\n\n";
    md << "## Claims\n\n| claim | measured | verdict |\n| --- | --- | --- |\n";
    for (const Claim& c : claims.claims) md << "| " << c.claim << " | " << c.measured << " | " << c.verdict << " |\n";
    md << "\n## Error against run time (seed 1, r_c = 0.25, errors over the shell probes)\n\n"
       << "| method | N_n(h_mod) % | k | median time (s) | pairs | E_r median | E_r p90 | E_dir median | E_dir p90 | E_mod median | E_mod p90 |\n"
       << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
    char buf[512];
    for (const MethodCost& m : claims.costs) {
      std::snprintf(buf, sizeof buf, "| %s | %s | %s | %.4g | %llu | %.3g | %.3g | %.3g | %.3g | %.3g | %.3g |\n",
                    m.method.c_str(), orDash(m.neighbourPercent).c_str(), orDash(m.ratio).c_str(), m.medianS,
                    static_cast<unsigned long long>(m.pairs),
                    m.eRMedian, m.eRP90, m.eDirMedian, m.eDirP90, m.eModMedian, m.eModP90);
      md << buf;
    }
    md << "\n![error against run time](error-vs-time.png)\n\n## Figures\n\n";
    for (const auto& [file, title] : figures) md << "### " << title << "\n\n![" << title << "](" << file << ")\n\n";
    md << "## Stiff and extreme cases\n\nEach case evaluates eq. (3) at the particle nearest the centre, the one "
          "nearest r = r_c and the outermost, with one h = (h/r_c)·r_c for all, and recomputes the same sums in long "
          "double. *rel* is the worst |double − long double| / |long double| over the three (the estimator as it runs, "
          "a plain double sum, a Neumaier-compensated one); *κ* is Σ|terms| / |Σ terms| at the centre, where the exact "
          "field vanishes and the terms cancel; the last column is |SPH| / |exact| at r ≈ r_c, which eq. (8) sends to "
          "0 as h → ∞ (for γ > 1/3, as the analytic h^(1−3γ) says; the paper states γ > 2/3).\n\n"
          "| case | N | h/r_c | finite or flagged | rel estimator | rel plain | rel compensated | digits saved | κ centre | SPH/exact at r_c | centre flags |\n"
          "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for (const StabilityResult& r : stability) {
      std::snprintf(buf, sizeof buf, "| %s | %zu | %g | %s | %.2e | %.2e | %.2e | %.2f | %.3g | %.3g | %s |\n",
                    r.c.name.c_str(), r.c.n, r.c.hOverRc, r.allFiniteOrFlagged ? "yes" : "**no**", r.worstRelEstimator,
                    r.worstRelNaive, r.worstRelCompensated, digitsSaved(r), r.centreCondition, r.limitRatio,
                    errorFlagNames(r.probes.front().flags).c_str());
      md << buf;
    }
    md << "\n## Wall time\n\n| part | s |\n| --- | --- |\n";
    for (const Part& p : parts) {
      std::snprintf(buf, sizeof buf, "| %s | %.1f |\n", p.name.c_str(), p.seconds);
      md << buf;
    }
    std::snprintf(buf, sizeof buf, "| total | %.1f |\n", total);
    md << buf;
    writeFile(work / "report.md", md.str());

    ht << "<!doctype html><html><head><meta charset=\"utf-8\"><title>sphx reproduce</title><style>"
          "body{font-family:DejaVu Sans,sans-serif;max-width:1250px;margin:2em auto;color:#222}"
          "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:4px 8px;vertical-align:top}"
          "th{background:#eee}img{max-width:100%}</style></head><body>\n";
    ht << "<h1>sphx reproduce: Capuzzo-Dolcetta &amp; Di Lisio, Force Error Optimization in SPH</h1>\n";
    ht << "<p>" << (a.quick ? "Quick" : "Full") << " run: N = " << cfg.n << ", " << cfg.seeds.size()
       << " seeds, r_c = 0.25, 0.5, 1, γ = 5/3, " << cfg.perShell << " probes per shell, " << cfg.hValues
       << " h values, " << cfg.repeat << " timed repeats. Machine: " << std::thread::hardware_concurrency()
       << " hardware threads, " << claims.threads << " OpenMP threads, " << html(cpuModel()) << ", "
       << instructionSets() << ". Total " << total << " s.</p>\n";
    ht << "<h2>Claims</h2><table><tr><th>claim</th><th>measured</th><th>verdict</th></tr>\n";
    for (const Claim& c : claims.claims)
      ht << "<tr><td>" << html(c.claim) << "</td><td>" << html(c.measured) << "</td><td>" << html(c.verdict) << "</td></tr>\n";
    ht << "</table>\n<h2>Error against run time</h2><img src=\"error-vs-time.png\" alt=\"error against run time\">\n";
    ht << "<table><tr><th>method</th><th>N_n(h_mod) %</th><th>k</th><th>median s</th><th>pairs</th><th>E_r median</th>"
          "<th>E_r p90</th><th>E_dir median</th><th>E_dir p90</th></tr>\n";
    for (const MethodCost& m : claims.costs) {
      std::snprintf(buf, sizeof buf,
                    "<tr><td>%s</td><td>%s</td><td>%s</td><td>%.4g</td><td>%llu</td><td>%.3g</td><td>%.3g</td><td>%.3g</td><td>%.3g</td></tr>\n",
                    m.method.c_str(), orDash(m.neighbourPercent).c_str(), orDash(m.ratio).c_str(), m.medianS,
                    static_cast<unsigned long long>(m.pairs),
                    m.eRMedian, m.eRP90, m.eDirMedian, m.eDirP90);
      ht << buf;
    }
    ht << "</table>\n<h2>Figures</h2>\n";
    for (const auto& [file, title] : figures)
      ht << "<h3>" << html(title) << "</h3><img src=\"" << file << "\" alt=\"" << html(title) << "\">\n";
    ht << "<h2>Stiff and extreme cases</h2><p>As in report.md and stability.csv: double against long double "
          "recomputation of the same sums, and the condition at the centre.</p><table><tr><th>case</th><th>N</th>"
          "<th>h/r_c</th><th>finite or flagged</th><th>rel estimator</th><th>rel plain</th><th>rel compensated</th>"
          "<th>digits saved</th><th>κ centre</th><th>SPH/exact at r_c</th><th>centre flags</th></tr>\n";
    for (const StabilityResult& r : stability) {
      std::snprintf(buf, sizeof buf,
                    "<tr><td>%s</td><td>%zu</td><td>%g</td><td>%s</td><td>%.2e</td><td>%.2e</td><td>%.2e</td><td>%.2f</td>"
                    "<td>%.3g</td><td>%.3g</td><td>%s</td></tr>\n",
                    html(r.c.name).c_str(), r.c.n, r.c.hOverRc, r.allFiniteOrFlagged ? "yes" : "no", r.worstRelEstimator,
                    r.worstRelNaive, r.worstRelCompensated, digitsSaved(r), r.centreCondition, r.limitRatio,
                    errorFlagNames(r.probes.front().flags).c_str());
      ht << buf;
    }
    ht << "</table>\n<h2>Wall time</h2><table><tr><th>part</th><th>s</th></tr>\n";
    for (const Part& p : parts) {
      std::snprintf(buf, sizeof buf, "<tr><td>%s</td><td>%.1f</td></tr>\n", html(p.name).c_str(), p.seconds);
      ht << buf;
    }
    ht << "</table></body></html>\n";
    writeFile(work / "report.html", ht.str());
    checkInterrupt();

    // Into place: figures and claims first, the reports last; each rename replaces one file atomically.
    std::vector<std::string> order;
    for (const auto& [file, title] : figures) order.push_back(file);
    for (const char* f : {"claims.csv", "stability.csv", "report.md", "report.html"}) order.emplace_back(f);
    for (const std::string& f : order) {
      fs::rename(work / f, dir / f, ec);
      if (ec) throw OutputError("cannot move " + f + " into " + dir.string() + ": " + ec.message());
    }
    std::fprintf(stderr, "sphx reproduce: done in %.1f s; report in %s\n", total, (dir / "report.html").c_str());
  } catch (const std::runtime_error& e) {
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
  cmd->callback([args] { runReproduce(*args); });
}

}  // namespace sphx::cli
