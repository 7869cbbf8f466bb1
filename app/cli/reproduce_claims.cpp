#include "reproduce_claims.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>

#include "sphx/bias.hpp"
#include "sphx/sampler.hpp"
#include "sphx/stats.hpp"
#include "sphx/study.hpp"
#include "scene_common.hpp"
#include "workbench.hpp"

namespace sphx::cli {

std::string num(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string spread(const std::vector<double>& perSeed, double scale, const char* unit) {
  const auto [lo, hi] = std::minmax_element(perSeed.begin(), perSeed.end());
  return num(scale * median(perSeed)) + unit + " (" + num(scale * *lo) + "–" + num(scale * *hi) + unit + ")";
}

namespace {

// The paper's three-shell study (E_r-optimal method) for one r_c and seed.
scenes::SceneParams sceneParams(const ClaimsConfig& cfg, double rc, std::uint64_t seed) {
  scenes::SceneParams p;
  p.n = cfg.n;
  p.rc = rc;
  p.seed = seed;
  p.gamma = cfg.gamma;
  p.kernel = cfg.kernel;
  p.perShell = cfg.perShell;
  p.hValues = cfg.hValues;
  p.window = cfg.optimum.window;
  p.emodChoice = cfg.optimum.modulus;
  return p;
}

// Which optimum a claim rests on: the window of neighbour counts and, where h_opt(E_mod) enters, the crossing.
std::string definitionText(const NeighbourWindow& w, ModulusChoice c) {
  const std::string window = w.whole() ? "global optima (every h > 0)"
                                       : "optima within N_n = " + num(w.lo) + "–" + num(w.hi) + " % of N";
  return window + "; h_opt(E_mod): " + modulusChoiceWords(c);
}

// "inner m (lo–hi %); middle …" for per-shell, per-seed neighbour fractions (% of N); the shells whose
// median lies outside 5-20 % are added to `off`.
std::string neighbourFractions(const std::array<std::vector<double>, 3>& perShell, std::string& off) {
  std::string measured;
  for (std::size_t s = 0; s < 3; ++s) {
    measured += std::string(s ? "; " : "") + kShell[s] + " " + spread(perShell[s], 1.0, " %");
    const double m = median(perShell[s]);
    if (!(m >= 5.0 && m <= 20.0)) off += std::string(off.empty() ? "" : ", ") + kShell[s] + " " + num(m) + " %";
  }
  return measured;
}

struct ShellValues {
  // [rc][shell][seed]
  std::vector<std::array<std::vector<double>, 3>> nEmodPct, eRMin, eDirAt2;
  // [choice][shell][seed] at r_c = rcs[0]: the E_mod-optimal neighbour fraction under each choice of crossing
  std::array<std::array<std::vector<double>, 3>, 3> nEmodByChoice;
};

// Sect. 4 at points of the shell r = r_c (Fibonacci directions), one h = r_c/2, averaged over many
// samples: the Monte-Carlo sum eq. (14) should average to the smoothed exact field S, SPH to S + B with
// B of eq. (15), which is 0 for γ = 2.
Claim measureMonteCarlo(const ClaimsConfig& cfg, const std::function<void(const std::string&)>& next) {
  const double rc = cfg.rcs.front(), h = 0.5 * rc;
  const std::size_t samples = std::max<std::size_t>(16, 12 * cfg.seeds.size());
  constexpr int kPoints = 20;
  Positions pts(3, kPoints);
  for (int i = 0; i < kPoints; ++i) {
    const double mu = 1.0 - 2.0 * (i + 0.5) / kPoints, phi = i * std::numbers::pi * (3.0 - std::sqrt(5.0));
    pts.col(i) = rc * Vec3(std::sqrt(1 - mu * mu) * std::cos(phi), std::sqrt(1 - mu * mu) * std::sin(phi), mu);
  }
  const PlummerModel model(rc);
  const Polytrope e2{2.0, 1.0}, eg{cfg.gamma, 1.0};
  // S at every point for γ = 2 and the study's γ, and B of eq. (15) for the latter (B is 0 for γ = 2).
  std::array<std::vector<Vec3>, 2> smooth;
  std::vector<Vec3> bias;
  for (int i = 0; i < kPoints; ++i) {
    smooth[0].push_back(smoothedExactField(model, e2, pts.col(i), h, cfg.kernel));
    smooth[1].push_back(smoothedExactField(model, eg, pts.col(i), h, cfg.kernel));
    bias.push_back(sphBiasEq15(model, eg, pts.col(i), h, cfg.kernel));
  }
  // By symmetry the biases are radial. Each sample gives one number per estimator: the mean over the
  // points of (estimate − S)·r̂ / |S|. The points share the sample, so only the samples are independent:
  // the standard error is taken over the samples.
  struct Radial {
    std::vector<double> perSample;
    double mean() const { return sum() / static_cast<double>(perSample.size()); }
    double sum() const {
      double t = 0.0;
      for (const double x : perSample) t += x;
      return t;
    }
    double se() const {
      const double m = mean(), n = static_cast<double>(perSample.size());
      double v = 0.0;
      for (const double x : perSample) v += (x - m) * (x - m);
      return std::sqrt(v / (n - 1.0) / n);
    }
  };
  Radial rMc, rS2, rS;
  next("claims: Monte-Carlo against SPH over " + std::to_string(samples) + " samples");
  for (std::size_t s = 0; s < samples; ++s) {
    const ParticleSet ps = ParticleSet::equalMass(samplePlummer(model, cfg.n, 1000 + s));
    const Positions m =
        withKernel(cfg.kernel, [&]<class K>(K) { return monteCarloField<K>(ps, model, eg, h, pts); });
    double dMc = 0.0, dS2 = 0.0, dS = 0.0;
    for (int i = 0; i < kPoints; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const Vec3 rhat = pts.col(i).normalized();
      dMc += (m.col(i) - smooth[1][k]).dot(rhat) / smooth[1][k].norm() / kPoints;
      dS2 += (sphFieldAtPoint(ps, e2, h, pts.col(i), cfg.kernel) - smooth[0][k]).dot(rhat) / smooth[0][k].norm() / kPoints;
      dS += (sphFieldAtPoint(ps, eg, h, pts.col(i), cfg.kernel) - smooth[1][k]).dot(rhat) / smooth[1][k].norm() / kPoints;
    }
    rMc.perSample.push_back(dMc);
    rS2.perSample.push_back(dS2);
    rS.perSample.push_back(dS);
  }
  double predicted = 0.0;
  for (int i = 0; i < kPoints; ++i)
    predicted += bias[static_cast<std::size_t>(i)].dot(pts.col(i).normalized()) /
                 smooth[1][static_cast<std::size_t>(i)].norm() / kPoints;
  auto pm = [](const Radial& r) { return num(r.mean()) + " ± " + num(r.se(), 2); };
  Claim c{"monte_carlo_bias",
          "Sect. 4: the Monte-Carlo estimate eq. (14) averages to the (kernel-smoothed) exact field S, while SPH "
          "carries the bias of eq. (15), which vanishes for P ∝ ρ²",
          "", "", ""};
  c.measured = "radial (estimate − S)·r̂/|S| at 20 points of r = r_c, h = r_c/2, " + std::to_string(samples) +
               " samples of N = " + std::to_string(cfg.n) + ": MC " + pm(rMc) + "; SPH γ = 2 " + pm(rS2) +
               "; SPH γ = " + num(cfg.gamma, 4) + " " + pm(rS) + " against eq. (15)'s " + num(predicted);
  const bool mcOk = std::abs(rMc.mean()) <= 3.0 * rMc.se();
  const bool sph2Ok = std::abs(rS2.mean()) <= 3.0 * rS2.se();
  const bool eq15Ok = std::abs(rS.mean() - predicted) <= 3.0 * rS.se();
  c.verdict = mcOk && sph2Ok && eq15Ok
                  ? "confirmed (each within 3 standard errors)"
                  : std::string("deviates:") + (mcOk ? "" : " MC is off S by " + pm(rMc) + ";") +
                        (sph2Ok ? "" : " SPH at γ = 2 is off S by " + pm(rS2) + ";") +
                        (eq15Ok ? ""
                                : " SPH at γ = " + num(cfg.gamma, 4) + " is off S + B by " + num(rS.mean() - predicted) +
                                      " (the density estimate's own bias, which eq. (15) leaves out);");
  return c;
}

}  // namespace

ClaimsResult measureClaims(const ClaimsConfig& cfg, const std::function<void(int, int, const std::string&)>& progress,
                           const std::function<bool()>& interrupted, const scenes::Control& control) {
  const int total = static_cast<int>(cfg.seeds.size() * (cfg.rcs.size() + 1)) + 1;
  int step = 0;
  auto next = [&](const std::string& what) {
    if (interrupted()) throw std::runtime_error("interrupted");
    progress(++step, total, what);
  };
  ClaimsResult out;
  out.threads = static_cast<std::size_t>(omp_get_max_threads());
  ShellValues v;
  v.nEmodPct.resize(cfg.rcs.size());
  v.eRMin.resize(cfg.rcs.size());
  v.eDirAt2.resize(cfg.rcs.size());
  std::vector<double> dk2Cost, dkCbrtCost, dk2Pairs, dkCbrtPairs, cheapestSameError;
  for (const std::uint64_t seed : cfg.seeds) {
    for (std::size_t c = 0; c < cfg.rcs.size(); ++c) {
      next("claims: seed " + std::to_string(seed) + ", r_c = " + num(cfg.rcs[c]));
      Study study(scenes::shellStudy(sceneParams(cfg, cfg.rcs[c], seed)));
      study.setControl(WorkControl{control.cancelled, control.progress});
      if (control.memoryLimit) study.setMemoryLimit(control.memoryLimit);
      const auto& optima = study.optima();
      const auto& curves = study.curves();
      const auto& shell = study.probes().shell;
      std::array<std::vector<double>, 3> nn, er, ed;
      for (std::size_t q = 0; q < optima.size(); ++q) {
        const auto s = static_cast<std::size_t>(shell[q]);
        nn[s].push_back(100.0 * optima[q].byEmod.nNgb / static_cast<double>(cfg.n));
        er[s].push_back(optima[q].byEr.errors.eR);
        const double h2 = 2.0 * optima[q].byEmod.h;  // fig. 10 at h/h_opt = 2
        ed[s].push_back(decomposeError(curves[q].exact, study.fieldAt(q, h2)).eDir);
      }
      if (c == 0) {  // the same curves under each choice of crossing: only the optima are searched again
        for (std::size_t k = 0; k < kModulusChoices.size(); ++k) {
          StudyParams sp = study.params();
          sp.optimum.modulus = kModulusChoices[k];
          study.setParams(sp);
          std::array<std::vector<double>, 3> byChoice;
          for (std::size_t q = 0; q < study.optima().size(); ++q)
            byChoice[static_cast<std::size_t>(shell[q])].push_back(100.0 * study.optima()[q].byEmod.nNgb /
                                                                    static_cast<double>(cfg.n));
          for (std::size_t s = 0; s < 3; ++s) v.nEmodByChoice[k][s].push_back(median(byChoice[s]));
        }
      }
      for (std::size_t s = 0; s < 3; ++s) {
        v.nEmodPct[c][s].push_back(median(nn[s]));
        v.eRMin[c][s].push_back(median(er[s]));
        double sum = 0.0;
        int count = 0;
        for (const double e : ed[s])
          if (std::isfinite(e)) sum += e, ++count;
        v.eDirAt2[c][s].push_back(count > 0 ? sum / count : std::nan(""));
      }
    }
    // Whole-field runs on this seed's sample at r_c = rcs[0]: single kernels, and the double kernel with
    // k = 2 and ∛2 at several h_mod; errors at the shell probes.
    next("claims: seed " + std::to_string(seed) + ", whole-field costs");
    scenes::Workbench bench;
    scenes::Needs needs;
    scenes::StudyNeed sn;
    sn.params = scenes::shellStudy(sceneParams(cfg, cfg.rcs.front(), seed));
    needs.studies.push_back(sn);
    using K = scenes::FieldNeed::Kind;
    const double cbrt2 = std::cbrt(2.0);
    for (const double pc : {1.0, 2.0, 5.0, 10.0, 20.0}) needs.fields.push_back({K::Single, pc, 1.0});
    for (const double pc : {1.0, 2.0, 5.0, 10.0}) needs.fields.push_back({K::Double, pc, 2.0});
    for (const double pc : {2.0, 5.0, 10.0}) needs.fields.push_back({K::Double, pc, cbrt2});
    needs.repeat = cfg.repeat;
    needs.timeOracle = seed == cfg.seeds.front();  // the per-probe E_r optimum, found by the sweep
    needs.studies.front().depth = scenes::Depth::Optima;
    const scenes::Results res = bench.fulfil(needs, control);
    if (needs.timeOracle) {
      std::vector<double> r, d, m;
      for (const ProbeOptima& o : res.studies.front().optima) {
        r.push_back(o.byEr.errors.eR);
        d.push_back(o.byEr.errors.eDir);
        m.push_back(o.byEr.errors.eMod);
      }
      out.costs.push_back({"per-probe E_r optimum (oracle: the sweep)", std::nan(""), std::nan(""), res.oracleMedianS,
                           res.oraclePairs, median(r), quantile(r, 0.9), median(d), quantile(d, 0.9), median(m),
                           quantile(m, 0.9)});
    }
    auto stats = [](const scenes::FieldResult& f, double ErrorTerms::*m) {
      std::vector<double> x;
      for (const ErrorTerms& e : f.probeErrors) x.push_back(e.*m);
      return std::array<double, 2>{median(x), quantile(x, 0.9)};
    };
    const scenes::FieldResult* single10 = nullptr;
    const scenes::FieldResult* dk2at10 = nullptr;
    const scenes::FieldResult* dkCat10 = nullptr;
    for (const auto& f : res.fields) {
      if (f.need.neighbourPercent == 10.0) {
        if (f.need.kind == K::Single) single10 = &f;
        else if (f.need.ratio == 2.0) dk2at10 = &f;
        else dkCat10 = &f;
      }
      if (seed == cfg.seeds.front()) {
        const auto r = stats(f, &ErrorTerms::eR), d = stats(f, &ErrorTerms::eDir), m = stats(f, &ErrorTerms::eMod);
        out.costs.push_back({f.need.kind == K::Single ? "single kernel" : "double kernel", f.need.neighbourPercent,
                             f.need.ratio, f.medianS, f.pairs, r[0], r[1], d[0], d[1], m[0], m[1]});
      }
    }
    if (single10 == nullptr || dk2at10 == nullptr || dkCat10 == nullptr)
      throw std::logic_error("the 10 % runs are missing from the whole-field needs");
    dk2Cost.push_back(dk2at10->medianS / single10->medianS);
    dkCbrtCost.push_back(dkCat10->medianS / single10->medianS);
    dk2Pairs.push_back(static_cast<double>(dk2at10->pairs) / static_cast<double>(single10->pairs));
    dkCbrtPairs.push_back(static_cast<double>(dkCat10->pairs) / static_cast<double>(single10->pairs));
    // The cheapest double kernel (any k, any h_mod) whose median E_r is at most the single kernel's at 10 %.
    const double target = stats(*single10, &ErrorTerms::eR)[0];
    double best = std::nan("");
    for (const auto& f : res.fields)
      if (f.need.kind == K::Double && stats(f, &ErrorTerms::eR)[0] <= target)
        best = std::isnan(best) ? f.medianS / single10->medianS : std::min(best, f.medianS / single10->medianS);
    cheapestSameError.push_back(best);
  }

  const std::size_t nr = cfg.rcs.size();
  // C1: the E_mod-optimal h gives about 10 % of N, whatever the shell and r_c.
  {
    Claim c{"emod_neighbours_10pct",
            "The E_mod-optimal h corresponds to about 10 % of N as neighbours, independent of the position and of r_c "
            "(Sect. 3.1, figs 11-13)",
            "", "", ""};
    std::string off;  // the shells whose median lies outside 5-20 %
    c.measured = neighbourFractions(v.nEmodPct[0], off);
    const bool ok = off.empty();
    double worst = 0.0;  // how far the other r_c are from the first, seed by seed
    for (std::size_t r = 1; r < nr; ++r)
      for (std::size_t s = 0; s < 3; ++s)
        for (std::size_t i = 0; i < cfg.seeds.size(); ++i)
          worst = std::max(worst, std::abs(v.nEmodPct[r][s][i] - v.nEmodPct[0][s][i]));
    c.measured += " of N (median over the probes; median and range over " + std::to_string(cfg.seeds.size()) +
                  " seeds; r_c = " + num(cfg.rcs.front()) + "; the other r_c differ by at most " + num(worst) +
                  " points)";
    c.verdict = ok ? "confirmed (every shell within 5-20 %)" : "deviates: " + off + " of N, against about 10 %";
    out.claims.push_back(c);
  }
  // C1 under each definition of the E_mod-optimal h (every crossing |a| = |e| has E_mod = 0).
  for (std::size_t k = 0; k < kModulusChoices.size(); ++k) {
    Claim c{"emod_neighbours_" + modulusChoiceName(kModulusChoices[k]),
            "As above, with h_opt(E_mod) the " + modulusChoiceWords(kModulusChoices[k]) + " (README, \"The global optimum\")", "", "", ""};
    std::string off;
    c.measured = neighbourFractions(v.nEmodByChoice[k], off) + " of N (r_c = " + num(cfg.rcs.front()) + ")";
    c.verdict = off.empty() ? "confirmed (every shell within 5-20 %)" : "deviates: " + off + " of N, against about 10 %";
    c.definition = definitionText(cfg.optimum.window, kModulusChoices[k]) +
                   (kModulusChoices[k] == cfg.optimum.modulus ? "; the double kernel's h_mod" : "");
    out.claims.push_back(c);
  }
  // C2: doubling h_opt gives E_dir within 10 %.
  {
    Claim c{"edir_at_2hopt", "h = 2 h_opt (h_opt minimising E_mod) gives E_dir within 10 % (fig. 10)", "", "", ""};
    std::string bad;
    for (std::size_t s = 0; s < 3; ++s) {
      c.measured += std::string(s ? "; " : "") + kShell[s] + " " + spread(v.eDirAt2[0][s]);
      const double m = median(v.eDirAt2[0][s]);
      if (!(m <= 0.10)) bad += std::string(bad.empty() ? "" : ", ") + kShell[s] + " " + num(m) + " (+" + num(m - 0.10) + ")";
    }
    c.measured += " (mean E_dir over each shell's probes)";
    c.verdict = bad.empty() ? "confirmed" : "deviates: " + bad;
    out.claims.push_back(c);
  }
  // C3: double-kernel cost.
  for (const auto& [id, k, paper, cost, pairs] :
       {std::tuple{"dk_cost_k2", "2", 9.0, &dk2Cost, &dk2Pairs}, std::tuple{"dk_cost_cbrt2", "∛2", 3.0, &dkCbrtCost, &dkCbrtPairs}}) {
    Claim c{id,
            std::string("The double-kernel cost is ≈ ") + (paper == 9.0 ? "1 + 2³" : "1 + 2") +
                " times the single kernel for k = " + k + " (Sect. 3.1; N_n(h_mod) = 10 % of N)",
            "time ratio " + spread(*cost) + ", pair ratio " + spread(*pairs) + " (" + std::to_string(out.threads) +
                " threads)",
            "", ""};
    // The paper's cost is the operation count (CPU time on one DEC Alpha core ∝ kernel pairs); the run
    // time here also holds the h-independent work (the tree walk, the passes), so both are reported and
    // the verdict is on the pairs.
    const double m = median(*pairs);
    const std::string dev = num(100.0 * (m / paper - 1.0), 2) + " %";
    c.verdict = (std::abs(m / paper - 1.0) <= 0.3 ? "confirmed in kernel pairs (" + num(m) + " vs " + num(paper) + ", " + dev + ")"
                                                  : "deviates in kernel pairs: " + num(m) + " vs " + num(paper) + " (" + dev + ")") +
                "; in run time the ratio is " + num(median(*cost)) + " here";
    // The honest cost axis: say when run time and pairs tell different stories.
    const double disagree = median(*cost) / m;
    if (disagree > 2.0 || disagree < 0.5)
      c.verdict += " (time and pairs disagree by " + num(disagree > 1.0 ? disagree : 1.0 / disagree) + "×)";
    else
      c.verdict += " (time and pairs agree within 2×)";
    out.claims.push_back(c);
  }
  // C4: at the same error, a smaller h_mod keeps the double kernel under 2× the single kernel.
  {
    Claim c{"dk_same_error_under_2x",
            "With a smaller h_mod the double kernel reaches the single kernel's error at less than twice its cost "
            "(Sect. 3.1)",
            "", "", ""};
    std::vector<double> finite;
    for (const double x : cheapestSameError)
      if (std::isfinite(x)) finite.push_back(x);
    if (finite.empty()) {
      c.measured = "no double-kernel configuration reached the median E_r of the 10 % single kernel";
      c.verdict = "deviates: the same error was not reached";
    } else {
      c.measured = "cheapest double kernel with median E_r ≤ the 10 % single kernel's: " + spread(finite) +
                   " × its time (" + std::to_string(finite.size()) + " of " + std::to_string(cheapestSameError.size()) +
                   " seeds reached it)";
      c.verdict = median(finite) < 2.0 ? "confirmed" : "deviates: " + num(median(finite)) + " × (limit 2 ×)";
    }
    out.claims.push_back(c);
  }
  // C5: the best E_r is in the middle shell; the error falls as r_c grows.
  {
    Claim c{"best_er_middle_shell", "The best E_r lies in the middle shell (Sect. 3.1, figs 1-2 and 6-8)", "", "", ""};
    std::array<double, 3> m{};
    for (std::size_t s = 0; s < 3; ++s) {
      m[s] = median(v.eRMin[0][s]);
      c.measured += std::string(s ? "; " : "") + kShell[s] + " " + spread(v.eRMin[0][s], 100.0, " %");
    }
    c.measured += " (median min E_r)";
    const auto best = static_cast<std::size_t>(std::min_element(m.begin(), m.end()) - m.begin());
    c.verdict = best == 1 ? "confirmed"
                          : std::string("deviates: the ") + kShell[best] + " shell is best, by " +
                                num(100.0 * (m[1] - m[best]), 2) + " points of E_r";
    out.claims.push_back(c);
  }
  {
    Claim c{"error_falls_with_rc", "The error falls as r_c grows (Sect. 4, eq. 21)", "", "", ""};
    std::vector<double> perRc;
    for (std::size_t r = 0; r < nr; ++r) {
      std::vector<double> all;
      for (std::size_t s = 0; s < 3; ++s) all.insert(all.end(), v.eRMin[r][s].begin(), v.eRMin[r][s].end());
      perRc.push_back(median(all));
      c.measured += std::string(r ? "; " : "") + "r_c = " + num(cfg.rcs[r]) + ": " + num(100.0 * perRc.back()) + " %";
    }
    c.measured += " (median min E_r over shells and seeds)";
    // Differences at the rounding level are no change: the sums differ only in their last bits.
    constexpr double kSame = 1e-9;
    const auto [lo, hi] = std::minmax_element(perRc.begin(), perRc.end());
    const bool same = *hi - *lo <= kSame * *hi;
    const bool falls = !same && perRc.back() < perRc.front() &&
                       std::adjacent_find(perRc.begin(), perRc.end(), [](double a, double b) {
                         return b > a * (1.0 + kSame);
                       }) == perRc.end();
    c.verdict = falls  ? "confirmed"
                : same ? "deviates: no change with r_c (to 1e-9 relative). With N and the seed fixed the sample only "
                         "scales with r_c, and every relative error is invariant under that scaling, so E_r cannot "
                         "depend on r_c here"
                       : "deviates: E_r does not fall steadily as r_c grows";
    out.claims.push_back(c);
  }
  for (Claim& c : out.claims)
    if (c.definition.empty()) c.definition = definitionText(cfg.optimum.window, cfg.optimum.modulus);
  out.claims.push_back(measureMonteCarlo(cfg, next));
  out.claims.back().definition = "no optimum: one h = r_c/2 (Sect. 4); " + scenes::kernelLabel(cfg.kernel);
  return out;
}

}  // namespace sphx::cli
