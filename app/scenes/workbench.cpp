#include "workbench.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "sphx/estimators.hpp"
#include "sphx/stats.hpp"

namespace sphx::scenes {

namespace {

// Samples kept for a return to an earlier value: enough for the most of any one figure (fig. 10's r_c
// panels), few enough that the memory of an evicted study's tables (about 110 MB at N = 10⁴) is soon
// reused by the next one rather than the kernel clearing fresh pages for every move.
constexpr std::size_t kMaxCachedStudies = 6;

void add(StageCounts& into, const StageCounts& c) {
  into.particles += c.particles;
  into.probes += c.probes;
  into.geometry += c.geometry;
  into.densities += c.densities;
  into.pressure += c.pressure;
  into.curves += c.curves;
  into.optima += c.optima;
  into.doubleKernel += c.doubleKernel;
}

template <class F>
double seconds(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::size_t neighboursFor(double percent, std::size_t n) {
  const auto c = static_cast<std::size_t>(std::llround(percent / 100.0 * static_cast<double>(n)));
  return std::clamp<std::size_t>(c, 1, n - 2);
}

}  // namespace

Workbench::Workbench() = default;
Workbench::~Workbench() = default;

Study& Workbench::studyFor(const StudyParams& p) {
  const SampleKey key{p.n, p.rc, p.seed, p.probes, p.hValues};
  auto it = m_studies.find(key);
  if (it == m_studies.end()) {
    if (m_studies.size() >= kMaxCachedStudies) {
      add(m_retired, m_studies.begin()->second->counts());
      m_studies.erase(m_studies.begin());
    }
    it = m_studies.emplace(key, std::make_unique<Study>(p)).first;
  }
  it->second->setParams(p);
  return *it->second;
}

StudyResult Workbench::runStudy(const StudyNeed& need, const std::function<void()>& step,
                                const CancelCheck& cancelled) {
  Study& s = studyFor(need.params);
  s.setCancelCheck(cancelled);
  struct Clear {
    Study& s;
    ~Clear() { s.setCancelCheck({}); }
  } clear{s};
  const int curvesBefore = s.counts().curves;
  StudyResult r;
  r.params = need.params;
  // Stage by stage, so a cancel request is seen between them.
  r.probes = s.probes();
  step();
  (void)s.geometry();
  step();
  (void)s.densities();
  step();
  r.curves = s.curves();
  step();
  if (s.counts().curves != curvesBefore) m_probeCurves += r.curves.size();
  const HGrid& grid = s.geometry().grid;
  r.h.resize(grid.size());
  for (std::size_t k = 0; k < grid.size(); ++k) r.h[k] = grid.h(k);
  const Positions& x = s.particles().positions();
  for (const ParticleId id : r.probes.ids) r.radius.push_back(x.col(static_cast<Eigen::Index>(id)).norm());
  if (need.depth >= Depth::Optima || need.fieldAtErOptimum || !need.modRatios.empty()) r.optima = s.optima();
  if (need.depth == Depth::DoubleKernel) r.doubleKernel = s.doubleKernel();
  const std::size_t np = r.curves.size();
  if (need.fieldAtErOptimum) {
    r.erField.resize(np);
    for (std::size_t p = 0; p < np; ++p) {
      r.erField[p] = r.optima[p].byEr.field;  // NaN where the optimum is undefined
    }
  }
  for (const double t : need.modRatios) {
    std::vector<ErrorTerms> row(np);
    for (std::size_t p = 0; p < np; ++p) {
      const double h = t * r.optima[p].byEmod.h;
      row[p] = decomposeError(r.curves[p].exact, std::isfinite(h) ? s.fieldAt(p, h)
                                                                   : Vec3::Constant(std::numeric_limits<double>::quiet_NaN()));
    }
    r.modRatio.push_back(std::move(row));
  }
  return r;
}

Results Workbench::fulfil(const Needs& needs, const Control& control) {
  if ((!needs.fields.empty() || needs.timeOracle) && needs.studies.empty())
    throw std::invalid_argument("timed runs need a study for their sample and probes");
  const int repeat = std::max(needs.repeat, 1);
  Results out;
  out.threads = static_cast<std::size_t>(omp_get_max_threads());
  constexpr int kStepsPerStudy = 4;
  const int total = kStepsPerStudy * static_cast<int>(needs.studies.size()) + static_cast<int>(needs.fields.size()) +
                    (needs.timeOracle ? 1 : 0);
  int done = 0;
  const auto step = [&] {
    ++done;
    if (control.progress) control.progress(done, total);
    if (control.cancelled && control.cancelled()) throw Cancelled();
  };
  for (const StudyNeed& need : needs.studies) out.studies.push_back(runStudy(need, step, control.cancelled));
  if (needs.fields.empty() && !needs.timeOracle) return out;

  const StudyParams& base = needs.studies.front().params;
  Study& s = studyFor(base);
  const ParticleSet& particles = s.particles();
  // The probes and their exact fields as studies[0] gave them: no stage is asked for again.
  const std::vector<ProbeCurves>& curves = out.studies.front().curves;
  const IdList& probes = out.studies.front().probes.ids;
  const Polytrope eos{base.gamma, base.K};
  for (const FieldNeed& f : needs.fields) {
    const SmoothingRule rule = f.kind == FieldNeed::Kind::Eta
                                   ? SmoothingRule{EtaRule{f.eta}}
                                   : SmoothingRule{FixedNeighbours{neighboursFor(f.neighbourPercent, particles.size())}};
    FieldEstimate est;
    std::vector<double> times;
    for (int i = 0; i < repeat; ++i) {
      times.push_back(seconds([&] {
        est = f.kind == FieldNeed::Kind::Double ? doubleKernelField(particles, eos, rule, f.ratio)
                                                : sphPressureField(particles, eos, rule, allParticles(particles.size()));
      }));
      ++m_wholeFieldRuns;
      m_wholeFieldPairs += est.pairs;
    }
    FieldResult fr;
    fr.need = f;
    fr.medianS = median(times);
    fr.minS = *std::min_element(times.begin(), times.end());
    fr.pairs = est.pairs;
    for (std::size_t p = 0; p < probes.size(); ++p) {
      const auto id = static_cast<Eigen::Index>(probes[p]);
      fr.probeErrors.push_back(decomposeError(curves[p].exact, est.field.col(id)));
      fr.probeNeighbours.push_back(est.neighbours[probes[p]]);
    }
    out.fields.push_back(std::move(fr));
    step();
  }
  if (needs.timeOracle) {
    std::vector<double> times;
    for (int i = 0; i < repeat; ++i) {
      Study fresh(base);
      fresh.setParticles(particles.positions());
      times.push_back(seconds([&] { (void)fresh.optima(); }));
      if (i == 0) {
        // The density table visits every pair once; each probe's curve visits its neighbours at every h.
        const std::uint64_t n = particles.size();
        out.oraclePairs = n * (n - 1) / 2;
        for (const ProbeCurves& pc : fresh.curves())
          out.oraclePairs += std::accumulate(pc.curve.nNgb.begin(), pc.curve.nNgb.begin() + static_cast<std::ptrdiff_t>(pc.curve.computed), std::uint64_t{0});
      }
    }
    out.oracleMedianS = median(times);
    step();
  }
  return out;
}

WorkCounts Workbench::counts() const {
  WorkCounts c;
  c.stages = m_retired;
  for (const auto& [key, study] : m_studies) add(c.stages, study->counts());
  c.wholeFieldRuns = m_wholeFieldRuns;
  c.wholeFieldPairs = m_wholeFieldPairs;
  c.probeCurves = m_probeCurves;
  return c;
}

}  // namespace sphx::scenes
