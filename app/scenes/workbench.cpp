#include "workbench.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "sphx/eos.hpp"
#include "sphx/estimators.hpp"
#include "sphx/stats.hpp"

namespace sphx::scenes {

namespace {

// Whole-field results kept (each a few numbers per probe).
constexpr std::size_t kMaxCachedFields = 64;

// Studies kept for a return to an earlier value: enough for the most of any one figure (the six kernels
// of kernel-comparison), few enough that the memory of an evicted study's tables (about 110 MB at
// N = 10⁴) is soon reused by the next one rather than the kernel clearing fresh pages for every move.
constexpr std::size_t kMaxCachedStudies = 6;

void add(StageCounts& into, const StageCounts& c) {
  into.particles += c.particles;
  into.probes += c.probes;
  into.grid += c.grid;
  into.neighbourhoods += c.neighbourhoods;
  into.geometry += c.geometry;
  into.densities += c.densities;
  into.pressure += c.pressure;
  into.curves += c.curves;
  into.optima += c.optima;
  into.doubleKernel += c.doubleKernel;
}

// The least recently used entry of a cache (`used` gives an entry's last use).
template <class Map, class Used>
typename Map::iterator leastUsed(Map& m, Used used) {
  return std::min_element(m.begin(), m.end(), [&](const auto& a, const auto& b) { return used(a.second) < used(b.second); });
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

bool needsOptima(const StudyNeed& need) {
  return need.depth >= Depth::Optima || need.fieldAtErOptimum || !need.modRatios.empty();
}

}  // namespace

Workbench::Workbench() = default;
Workbench::~Workbench() = default;

// r_c is not part of the key: a sample at another r_c is this one scaled (Rescaling), so the study stays
// at the r_c it was made with and its results are rescaled to the one asked for. The kernel is: each
// kernel keeps its own densities and optima, and takes the sample and the sorted neighbourhoods from a
// sibling study of another kernel (Study::shareSample) instead of making them again.
Workbench::SampleKey Workbench::keyOf(const StudyParams& p) { return {p.n, p.seed, p.probes, p.hValues, p.kernel}; }

Workbench::FieldKey Workbench::fieldKey(const StudyParams& base, const FieldNeed& f, int repeat) {
  SampleKey sample = keyOf(base);
  std::get<KernelKind>(sample) = f.kernel.value_or(base.kernel);
  return {sample, base.gamma, base.K, base.mass, f.kind, f.neighbourPercent, f.ratio, f.eta, repeat};
}

bool Workbench::fieldKept(const StudyParams& base, const FieldNeed& f, int repeat) const {
  return !f.perParticle && m_fields.count(fieldKey(base, f, repeat)) > 0;
}

Workbench::SiblingKey Workbench::siblingKey(const StudyParams& p) { return {p.n, p.seed, p.probes}; }

Study* Workbench::siblingOf(const StudyParams& p) {
  Study* found = nullptr;
  for (auto& [key, c] : m_studies) {
    if (siblingKey(c.study->params()) != siblingKey(p)) continue;
    if (found == nullptr || (c.study->hasNeighbourhoods() && !found->hasNeighbourhoods())) found = c.study.get();
  }
  return found;
}

Study& Workbench::studyFor(const StudyParams& p) {
  const SampleKey key = keyOf(p);
  auto it = m_studies.find(key);
  if (it == m_studies.end()) {
    if (m_studies.size() >= kMaxCachedStudies) {
      const auto lru = leastUsed(m_studies, [](const Cached& c) { return c.used; });
      add(m_retired, lru->second.study->counts());
      m_studies.erase(lru);
    }
    Study* sibling = siblingOf(p);
    StudyParams own = p;
    if (sibling != nullptr) own.rc = sibling->params().rc;  // siblings share one r_c, and so one sample
    auto made = std::make_unique<Study>(own);
    if (sibling != nullptr) made->shareSample(*sibling);
    it = m_studies.emplace(key, Cached{std::move(made), 0}).first;
  }
  it->second.used = ++m_uses;
  Study& s = *it->second.study;
  StudyParams own = p;
  own.rc = s.params().rc;
  s.setParams(own);
  return s;
}

StudyResult Workbench::runStudy(const StudyNeed& need, const Control& control) {
  Study& s = studyFor(need.params);
  s.setControl(WorkControl{control.cancelled, control.progress});
  struct Clear {
    Study& s;
    ~Clear() { s.setControl({}); }
  } clear{s};
  const auto step = [&] {
    if (control.cancelled && control.cancelled()) throw Cancelled();
  };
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
  // Everything below is computed at the study's own r_c, then rescaled to the one asked for.
  const Rescaling scale{need.params.rc / s.params().rc, 1.0, 1.0, need.params.gamma};
  const HGrid& grid = s.geometry().grid;
  r.h.resize(grid.size());
  for (std::size_t k = 0; k < grid.size(); ++k) r.h[k] = scale.length * grid.h(k);
  const PositionsView x = s.particles().positions();
  for (const ParticleId id : r.probes.ids) r.radius.push_back(scale.length * x.col(static_cast<Eigen::Index>(id)).norm());
  if (need.positions) r.positions = scale.length * x;
  if (needsOptima(need)) r.optima = s.optima();
  if (need.depth == Depth::DoubleKernel) r.doubleKernel = s.doubleKernel();
  const std::size_t np = r.curves.size();
  if (need.fieldAtErOptimum) {
    r.erAt.resize(np);
    const SweepGeometry& g = s.geometry();
    for (std::size_t p = 0; p < np; ++p) {
      const Optimum& o = r.optima[p].byEr;  // NaN where the optimum is undefined
      Optimum& at = r.erAt[p];
      at = o;
      if (need.erScale == 1.0 || !std::isfinite(o.h)) continue;
      // eq. (3) at t·h_opt; below the grid no probe has a neighbour (the estimate is 0).
      at.h = need.erScale * o.h;
      at.field = at.h < grid.h(0) ? Vec3(Vec3::Zero()) : s.fieldAt(p, at.h);
      at.errors = decomposeError(r.curves[p].exact, at.field);
      at.nNgb = sweepNeighbours(g, p, at.h);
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
  if (!scale.identity()) {
    rescale(r.curves, scale);
    rescale(r.optima, scale);
    rescale(r.doubleKernel, scale);
    for (Optimum& o : r.erAt) rescale(o, scale);
  }
  return r;
}

namespace {

// One timed whole-field run: a cost per particle (the h search: the neighbour count or the η rule's
// iterations) and per neighbour pair (ρ and ∇P/ρ; the double kernel's direction pass at h_dir = k·h_mod
// has k³ times the neighbours, in the cheaper symmetric form where h_dir is uniform). Measured on the
// reference machine (README "Cost estimates") per thread.
// The neighbours of each particle a field need's h gives (for the η rule, those of a uniform density).
double fieldNeighbours(const FieldNeed& f, std::size_t n, KernelKind kernel) {
  return static_cast<double>(f.kind == FieldNeed::Kind::Eta ? etaNeighbourCount(f.eta, n, kernel)
                                                            : neighboursFor(f.neighbourPercent, n));
}

double fieldSeconds(const FieldNeed& f, std::size_t n, KernelKind kernel, int threads) {
  const bool eta = f.kind == FieldNeed::Kind::Eta;
  const double nn = fieldNeighbours(f, n, kernel);
  const double N = static_cast<double>(n);
  const double dir = f.kind == FieldNeed::Kind::Double ? f.ratio * f.ratio * f.ratio * nn : 0.0;
  return (N * (eta ? 12e-6 : 6.5e-6) + N * nn * 9e-9 + N * dir * 4e-9) / std::max(threads, 1);
}

// Its peak memory: the pair lists of its widest pass (one j-cluster of 8 per entry, about 1.5 times
// the neighbours' worth per i-cluster of 4 at most every j-cluster; measured: 190 MB at N = 10⁵ with
// 10⁴ neighbours) and about 200 B per particle of positions, h, ρ, the field and their copies.
std::uint64_t fieldBytes(const FieldNeed& f, std::size_t n, KernelKind kernel) {
  const double nn = fieldNeighbours(f, n, kernel);
  const double widest = f.kind == FieldNeed::Kind::Double ? std::max(1.0, f.ratio * f.ratio * f.ratio) * nn : nn;
  const double N = static_cast<double>(n);
  const double entries = std::min(N / 8.0 + 1.0, 1.5 * widest / 8.0 + 16.0);
  return static_cast<std::uint64_t>(N * 200.0 + N / 4.0 * entries * 4.0);
}

}  // namespace

WorkEstimate Workbench::estimate(const Needs& needs) {
  WorkEstimate e;
  const int threads = omp_get_max_threads();
  const int repeat = std::max(needs.repeat, 1);
  std::vector<SampleKey> counted;  // by key: a study evicted and remade within one estimate is still one
  // The samples whose sorted neighbourhoods this estimate has counted: the kernels of one sample pass one
  // copy of them around (Study::shareSample), so a sibling's neighbourhoods stage adds no memory.
  std::vector<SiblingKey> sorted;
  std::uint64_t transient = 0;  // the studies run one after another: the widest transient counts once
  std::vector<std::pair<std::string, int>> sweeps;  // each description once, with how many studies it has
  for (const StudyNeed& need : needs.studies) {
    Study& s = studyFor(need.params);
    const SampleKey key = keyOf(need.params);
    const bool again = std::find(counted.begin(), counted.end(), key) != counted.end();
    SweepCost c = s.pendingCost(needsOptima(need), again);
    if (!again) counted.push_back(key);
    const SiblingKey sample = siblingKey(need.params);
    if (std::find(sorted.begin(), sorted.end(), sample) != sorted.end()) {
      if (!c.stages.empty()) {
        c.peakBytes -= c.stages.front().bytes;
        c.stages.front().bytes = 0;
      }
    } else {
      sorted.push_back(sample);
    }
    for (const StageCost& st : c.stages)
      if (st.seconds > 0.0) e.plan.push_back({st.stage, st.seconds});
    e.seconds += c.seconds();
    e.bytes += c.peakBytes - c.transientBytes;
    transient = std::max(transient, c.transientBytes);
    if (again || !(c.seconds() > 0.0)) continue;
    const std::string d = describeSweep(c);  // the kernels of one sample: "6 × N = 10000, 90 probes, …"
    const auto seen = std::find_if(sweeps.begin(), sweeps.end(), [&](const auto& entry) { return entry.first == d; });
    if (seen == sweeps.end()) sweeps.emplace_back(d, 1);
    else ++seen->second;
  }
  e.bytes += transient;
  std::ostringstream text;
  for (const auto& [d, times] : sweeps)
    text << (text.tellp() > 0 ? "; " : "") << (times > 1 ? std::to_string(times) + " × " : "") << d;
  if (!needs.studies.empty() && (!needs.fields.empty() || needs.timeOracle)) {
    Study& base = studyFor(needs.studies.front().params);
    const std::size_t n = base.particles().size();
    const KernelKind kernel = needs.studies.front().params.kernel;
    double fields = 0.0;
    std::size_t runs = 0;
    std::uint64_t fieldPeak = 0;  // the runs follow one another: the widest is the peak
    for (const FieldNeed& f : needs.fields) {
      if (fieldKept(needs.studies.front().params, f, repeat)) continue;
      runs += static_cast<std::size_t>(repeat);
      fields += repeat * fieldSeconds(f, n, f.kernel.value_or(kernel), threads);
      fieldPeak = std::max(fieldPeak, fieldBytes(f, n, f.kernel.value_or(kernel)));
    }
    e.bytes += fieldPeak;
    if (runs > 0) e.plan.push_back({"whole field", fields});
    e.seconds += fields;
    if (needs.timeOracle) {
      const SweepCost c = base.cost();  // a fresh sweep per repetition, beside the cached one
      e.plan.push_back({"timing the sweep", repeat * c.seconds()});
      e.seconds += repeat * c.seconds();
      e.bytes += c.peakBytes;
    }
    if (fields > 0.0) text << (text.tellp() > 0 ? "; " : "") << runs << " timed whole-field runs";
  }
  e.what = text.tellp() > 0 ? text.str() : std::string("nothing new to compute");
  e.text = e.what + ": about " + formatSeconds(e.seconds) + " and " + formatBytes(e.bytes);
  return e;
}

Results Workbench::fulfil(const Needs& needs, const Control& control) {
  if ((!needs.fields.empty() || needs.timeOracle) && needs.studies.empty())
    throw std::invalid_argument("timed runs need a study for their sample and probes");
  const int repeat = std::max(needs.repeat, 1);
  Results out;
  out.threads = static_cast<std::size_t>(omp_get_max_threads());
  if (control.started || control.memoryLimit) {
    const WorkEstimate e = estimate(needs);
    if (control.memoryLimit) requireMemory("the work (" + e.what + ")", e.bytes, control.memoryLimit());
    if (control.started) control.started(e);
  }
  const auto step = [&] {
    if (control.cancelled && control.cancelled()) throw Cancelled();
  };
  for (const StudyNeed& need : needs.studies) out.studies.push_back(runStudy(need, control));
  if (needs.fields.empty() && !needs.timeOracle) return out;

  const StudyParams& base = needs.studies.front().params;
  Study& s = studyFor(base);
  const ParticleSet& particles = s.particles();
  // The probes as studies[0] gave them (no stage is asked for again), and their exact field on the
  // study's own sample: the study stays at the r_c it was made with and hands out its curves rescaled to
  // the one asked for, while the runs below are on that sample; E_r, E_mod and E_dir are relative, the same
  // at every r_c, so the runs are kept without r_c in their key.
  const IdList& probes = out.studies.front().probes.ids;
  const Polytrope eos{base.gamma, base.K};
  const PositionsView x = particles.positions();
  std::vector<Vec3> exactAtProbes;
  for (const ParticleId id : probes) exactAtProbes.push_back(exactPressureField(s.model(), eos, x.col(static_cast<Eigen::Index>(id))));
  const double fieldRuns = static_cast<double>(std::count_if(needs.fields.begin(), needs.fields.end(), [&](const FieldNeed& f) {
                             return !fieldKept(base, f, repeat);
                           })) * repeat;
  int fieldRunsDone = 0;
  const auto report = [&](const char* stage, double fraction) {
    if (control.progress) control.progress(stage, fraction);
  };
  for (const FieldNeed& f : needs.fields) {
    const SmoothingRule rule = f.kind == FieldNeed::Kind::Eta
                                   ? SmoothingRule{EtaRule{f.eta}}
                                   : SmoothingRule{FixedNeighbours{neighboursFor(f.neighbourPercent, particles.size())}};
    const FieldKey key = fieldKey(base, f, repeat);
    if (const auto hit = m_fields.find(key); !f.perParticle && hit != m_fields.end()) {
      hit->second.second = ++m_uses;
      out.fields.push_back(hit->second.first);
      continue;
    }
    const KernelKind kernel = f.kernel.value_or(base.kernel);
    FieldEstimate est;
    std::vector<double> times;
    for (int i = 0; i < repeat; ++i) {
      times.push_back(seconds([&] {
        // Cancellable inside each run; no progress (the runs report as one stage, run by run).
        const WorkControl cancel{control.cancelled};
        est = f.kind == FieldNeed::Kind::Double
                  ? doubleKernelField(particles, eos, rule, f.ratio, cancel, kernel)
                  : sphPressureField(particles, eos, rule, allParticles(particles.size()), kernel, cancel);
      }));
      ++m_wholeFieldRuns;
      m_wholeFieldPairs += est.pairs;
      report("whole field", ++fieldRunsDone / fieldRuns);
      step();
    }
    FieldResult fr;
    fr.need = f;
    fr.medianS = median(times);
    fr.minS = *std::min_element(times.begin(), times.end());
    fr.pairs = est.pairs;
    for (std::size_t p = 0; p < probes.size(); ++p) {
      const auto id = static_cast<Eigen::Index>(probes[p]);
      fr.probeErrors.push_back(decomposeError(exactAtProbes[p], est.field.col(id)));
      fr.probeNeighbours.push_back(est.neighbours[probes[p]]);
    }
    if (f.perParticle) {  // relative errors: the same at the study's own r_c as at the one asked for
      fr.densityError.resize(particles.size());
      fr.eR.resize(particles.size());
      for (std::size_t j = 0; j < particles.size(); ++j) {
        const auto c = static_cast<Eigen::Index>(j);
        const Vec3 xj = x.col(c);
        fr.densityError[j] = std::abs(est.rho[j] / s.model().density(xj.norm()) - 1.0);
        fr.eR[j] = decomposeError(exactPressureField(s.model(), eos, xj), est.field.col(c)).eR;
      }
    }
    if (!f.perParticle) {
      if (m_fields.size() >= kMaxCachedFields)
        m_fields.erase(leastUsed(m_fields, [](const auto& entry) { return entry.second; }));
      m_fields[key] = {fr, ++m_uses};
    }
    out.fields.push_back(std::move(fr));
    step();
  }
  if (needs.timeOracle) {
    std::vector<double> times;
    for (int i = 0; i < repeat; ++i) {
      Study fresh(s.params());  // at the study's own r_c, whose particles these are
      fresh.setParticles(particles.positions());
      fresh.setCancelCheck(control.cancelled);
      times.push_back(seconds([&] { (void)fresh.optima(); }));
      report("timing the sweep", (i + 1.0) / repeat);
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
  for (const auto& [key, cached] : m_studies) add(c.stages, cached.study->counts());
  c.wholeFieldRuns = m_wholeFieldRuns;
  c.wholeFieldPairs = m_wholeFieldPairs;
  c.probeCurves = m_probeCurves;
  return c;
}

}  // namespace sphx::scenes
