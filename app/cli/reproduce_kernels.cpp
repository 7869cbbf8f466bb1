#include "reproduce_kernels.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "scene.hpp"
#include "sphx/stats.hpp"
#include "sphx/study.hpp"
#include "workbench.hpp"

namespace sphx::cli {

namespace {

// The fixed counts timed: powers of two from 16 up to a tenth of N.
std::vector<std::size_t> neighbourCounts(std::size_t n) {
  std::vector<std::size_t> out;
  for (std::size_t c = 16; c <= std::max<std::size_t>(16, n / 10); c *= 2) out.push_back(c);
  return out;
}

const KernelCost* findCost(const KernelComparison& k, KernelKind kernel, std::size_t nn) {
  for (const KernelCost& c : k.costs)
    if (c.kernel == kernel && c.neighbours == nn) return &c;
  return nullptr;
}
// Every (kernel, N_n) is measured: measureKernels times them all on the first seed.
const KernelCost& costOf(const KernelComparison& k, KernelKind kernel, std::size_t nn) {
  const KernelCost* c = findCost(k, kernel, nn);
  if (c == nullptr) throw std::logic_error("no fixed-count run of " + kernelName(kernel) + " at " + std::to_string(nn));
  return *c;
}

// At each N_n the kernels by median E_r; where the B-splines order M6 ≤ M5 ≤ M4 and the Wendland kernels
// C6 ≤ C4 ≤ C2 (the higher order erring less, as Dehnen & Aly find for the density at fixed N_n).
std::string orderingText(const KernelComparison& k) {
  std::string text, splines, wendland;
  std::vector<std::size_t> counts;
  for (const KernelCost& c : k.costs)
    if (std::find(counts.begin(), counts.end(), c.neighbours) == counts.end()) counts.push_back(c.neighbours);
  for (const std::size_t nn : counts) {
    std::vector<const KernelCost*> row;
    for (const KernelKind kernel : kKernelKinds) row.push_back(&costOf(k, kernel, nn));
    std::vector<const KernelCost*> sorted = row;
    std::sort(sorted.begin(), sorted.end(), [](auto* a, auto* b) { return a->eRMedian < b->eRMedian; });
    text += "N_n = " + std::to_string(nn) + ": ";
    for (std::size_t i = 0; i < sorted.size(); ++i)
      text += (i ? " < " : "") + kernelName(sorted[i]->kernel) + " " + num(sorted[i]->eRMedian);
    text += ". ";
    const auto er = [&](KernelKind kk) { return costOf(k, kk, nn).eRMedian; };
    if (er(KernelKind::M6) <= er(KernelKind::M5) && er(KernelKind::M5) <= er(KernelKind::M4))
      splines += (splines.empty() ? "" : ", ") + std::to_string(nn);
    if (er(KernelKind::WendlandC6) <= er(KernelKind::WendlandC4) && er(KernelKind::WendlandC4) <= er(KernelKind::WendlandC2))
      wendland += (wendland.empty() ? "" : ", ") + std::to_string(nn);
  }
  text += "Dehnen & Aly's ordering (the higher-order kernel the more accurate at the same N_n) would put M6 ≤ M5 ≤ "
          "M4 and C6 ≤ C4 ≤ C2; in the median force error the B-splines order so at N_n = " +
          (splines.empty() ? "none" : splines) + ", the Wendland kernels at N_n = " + (wendland.empty() ? "none" : wendland) +
          ". A likely reason, not measured here: at a fixed N_n a higher-order kernel's weight falls off sooner within "
          "the same support, so it averages over fewer particles in effect and its gradient is noisier.";
  return text;
}

// The runs no other run beats in both time and E_r, and the least E_r within M4's time at 64 neighbours.
std::string frontText(const KernelComparison& k) {
  std::vector<const KernelCost*> byTime;
  for (const KernelCost& c : k.costs) byTime.push_back(&c);
  std::sort(byTime.begin(), byTime.end(), [](auto* a, auto* b) { return a->medianS < b->medianS; });
  std::string text = "Not beaten in both run time and median E_r by any other run: ";
  double best = INFINITY;
  bool first = true;
  for (const KernelCost* c : byTime)
    if (c->eRMedian < best) {
      best = c->eRMedian;
      text += std::string(first ? "" : "; ") + kernelName(c->kernel) + " with N_n = " + std::to_string(c->neighbours) +
              " (" + num(1e3 * c->medianS) + " ms, E_r " + num(c->eRMedian) + ")";
      first = false;
    }
  text += ".";
  if (const KernelCost* m4 = findCost(k, KernelKind::M4, 64)) {
    const KernelCost* pick = m4;
    for (const KernelCost& c : k.costs)
      if (c.medianS <= m4->medianS && c.eRMedian < pick->eRMedian) pick = &c;
    text += " Within the time of M4 with 64 neighbours (" + num(1e3 * m4->medianS) + " ms, E_r " + num(m4->eRMedian) +
            "), the least median E_r is " + kernelName(pick->kernel) + " with N_n = " + std::to_string(pick->neighbours) +
            " (" + num(1e3 * pick->medianS) + " ms, E_r " + num(pick->eRMedian) + ").";
  }
  return text;
}

}  // namespace

KernelComparison measureKernels(const ClaimsConfig& cfg, const std::function<void(const std::string&)>& progress,
                                const std::function<bool()>& interrupted) {
  KernelComparison out;
  for (const KernelKind kernel : kKernelKinds) out.optima.push_back({kernel, {}, {}});
  StudyParams p;
  p.n = cfg.n;
  p.rc = cfg.rcs.front();
  p.gamma = cfg.gamma;
  p.probes = ShellProbes{cfg.perShell};
  p.hValues = cfg.hValues;
  p.optimum = cfg.optimum;
  const std::vector<std::size_t> counts = neighbourCounts(cfg.n);
  scenes::Workbench bench;  // one sample per seed, whose sorted neighbourhoods every kernel reuses
  for (const std::uint64_t seed : cfg.seeds) {
    p.seed = seed;
    const bool timed = seed == cfg.seeds.front();
    for (std::size_t i = 0; i < kKernelKinds.size(); ++i) {
      if (interrupted()) throw std::runtime_error("interrupted");
      p.kernel = kKernelKinds[i];
      progress("kernels: " + kernelName(p.kernel) + ", seed " + std::to_string(seed) +
               (timed ? ", with its fixed-count single kernels timed" : ""));
      scenes::Needs needs;
      needs.studies.push_back({p, scenes::Depth::Optima, false, 1.0, {}, false});
      // The fixed-count single kernels: the whole field with N_n = percent·N/100 neighbours, timed by the
      // workbench (median of the repeats), with the errors at the study's probes.
      if (timed)
        for (const std::size_t nn : counts)
          needs.fields.push_back({scenes::FieldNeed::Kind::Single,
                                  100.0 * static_cast<double>(nn) / static_cast<double>(cfg.n), 1.0});
      needs.repeat = std::max(cfg.repeat, 1);
      const scenes::Results res = bench.fulfil(needs);
      const scenes::StudyResult& st = res.studies.front();
      std::array<std::vector<double>, 3> er, nn;
      for (std::size_t q = 0; q < st.optima.size(); ++q) {
        const int s = st.probes.shell[q];
        const Optimum& o = st.optima[q].byEr;
        if (s < 0 || s > 2 || !std::isfinite(o.errors.eR)) continue;
        er[static_cast<std::size_t>(s)].push_back(o.errors.eR);
        nn[static_cast<std::size_t>(s)].push_back(100.0 * o.nNgb / static_cast<double>(cfg.n));
      }
      for (std::size_t s = 0; s < 3; ++s) {
        out.optima[i].minEr[s].push_back(median(er[s]));
        out.optima[i].neighbourPct[s].push_back(median(nn[s]));
      }
      for (std::size_t f = 0; f < res.fields.size(); ++f) {
        std::vector<double> e;
        for (const ErrorTerms& t : res.fields[f].probeErrors) e.push_back(t.eR);
        out.costs.push_back({p.kernel, counts[f], res.fields[f].medianS, res.fields[f].pairs, median(e)});
      }
    }
  }
  out.ordering = orderingText(out);
  out.front = frontText(out);
  return out;
}

void addKernelSection(Report& report, const KernelComparison& k) {
  report.heading("Kernels");
  report.paragraph(
      "Each kernel's E_r-optimal h at the shell probes (the global minimum, r_c = first of the study's r_c), the "
      "median over a shell's probes per seed, then its median (range) over the seeds; N_n at the optimum in % of N. "
      "ζ is the support in units of h, σ the normalisation of W = σ f(r/h)/h³.");
  std::vector<std::vector<std::string>> rows;
  for (const KernelOptimum& o : k.optima) {
    const KernelConstants c = kernelConstants(o.kernel);
    std::vector<std::string> row = {kernelName(o.kernel) + " (" + scenes::kernelLabel(o.kernel) + ")", num(c.support),
                                    num(c.norm * std::acos(-1.0), 4) + "/π"};
    for (std::size_t s = 0; s < 3; ++s) row.push_back(spread(o.minEr[s], 100.0, " %"));
    for (std::size_t s = 0; s < 3; ++s) row.push_back(spread(o.neighbourPct[s], 1.0, " %"));
    rows.push_back(row);
  }
  report.table({"kernel", "ζ", "σ", "min E_r inner", "min E_r middle", "min E_r outer", "N_n inner", "N_n middle",
                "N_n outer"},
               rows);
  report.paragraph("Fixed-count single kernels of every kernel on the first seed's sample: the whole field timed "
                   "(median of the repeats), E_r at every shell probe.");
  std::vector<std::vector<std::string>> costRows;
  for (const KernelCost& c : k.costs)
    costRows.push_back({kernelName(c.kernel), std::to_string(c.neighbours), num(1e3 * c.medianS), std::to_string(c.pairs),
                        num(c.eRMedian)});
  report.table({"kernel", "N_n", "median time (ms)", "pairs", "E_r median"}, costRows);
  report.paragraph("At a fixed N_n: " + k.ordering);
  report.paragraph("At a given cost: " + k.front);
}

std::string kernelsCsv(const KernelComparison& k) {
  std::string csv = "kernel,kind,shell_or_neighbours,min_er_median,neighbour_pct_median,median_s,pairs,er_median\n";
  char line[256];
  for (const KernelOptimum& o : k.optima)
    for (std::size_t s = 0; s < 3; ++s) {
      std::snprintf(line, sizeof line, "%s,optimum,%s,%.6g,%.6g,,,\n", kernelName(o.kernel).c_str(), kShell[s],
                    median(o.minEr[s]), median(o.neighbourPct[s]));
      csv += line;
    }
  for (const KernelCost& c : k.costs) {
    std::snprintf(line, sizeof line, "%s,fixed_count,%zu,,,%.6g,%llu,%.6g\n", kernelName(c.kernel).c_str(), c.neighbours,
                  c.medianS, static_cast<unsigned long long>(c.pairs), c.eRMedian);
    csv += line;
  }
  return csv;
}

}  // namespace sphx::cli
