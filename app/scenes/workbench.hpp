#pragma once
// What scenes ask for and the object that computes it. A scene lists studies (a sample, its probes, and
// how far down the stages it needs to go) and timed whole-field runs; the workbench keeps one Study
// per sample, probe set and kernel, so a later request that changes only γ or k reuses every stage
// above it. The Studies of one sample and probe set with different kernels share one sample and one
// sort of the probes' neighbourhoods, passed to whichever needs them (Study::shareSample): a new kernel
// redoes the grid's counts, the densities and what follows, and a return to a kernel seen before only
// recounts N_n on its grid as the neighbourhoods come back.
#include <cstdint>
#include <exception>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "sphx/cancel.hpp"
#include "sphx/cost.hpp"
#include "sphx/progress.hpp"
#include "sphx/errors.hpp"
#include "sphx/study.hpp"

namespace sphx::scenes {

enum class Depth : std::uint8_t { Curves, Optima, DoubleKernel };

struct StudyNeed {
  StudyParams params;
  Depth depth = Depth::Optima;
  bool fieldAtErOptimum = false;    // the SPH vector at each probe's E_r-optimal h (the overlay)
  double erScale = 1.0;             // … at erScale × that h instead (the explorer's h/h_opt)
  std::vector<double> modRatios;    // errors at h = t·h_opt(E_mod) for each t (fig. 10's E_dir(h/h_opt))
  bool positions = false;           // every particle's position (the 3-D view)
};

// A whole-field evaluation at all N particles of a study's sample, timed, with its errors at the probes,
// with its own kernel or that of the study (StudyParams::kernel of Needs::studies[0]).
struct FieldNeed {
  enum class Kind : std::uint8_t { Single, Double, Eta };
  Kind kind = Kind::Single;
  double neighbourPercent = 10.0;  // h_i (h_mod for the double kernel) gives this % of N as neighbours
  double ratio = 2.0;              // h_dir / h_mod (double kernel)
  double eta = 1.2;                // Kind::Eta: h_i = η (m_i/ρ_i)^{1/3}, single kernel
  bool perParticle = false;        // also every particle's density error and E_r (the 3-D view's colours)
  std::optional<KernelKind> kernel = std::nullopt;  // the kernel of this run; by default that of studies[0]
};

struct Needs {
  std::vector<StudyNeed> studies;
  std::vector<FieldNeed> fields;   // on the sample and probes of studies[0]
  int repeat = 1;                  // timed repetitions of each field run; the median is reported
  bool timeOracle = false;         // also time studies[0]'s sweep from scratch (the per-probe optimum)
};

struct StudyResult {
  StudyParams params;
  ProbeSet probes;
  std::vector<double> radius;      // |x| of each probe
  std::vector<ProbeCurves> curves;
  std::vector<double> h;           // the grid values the curves use
  std::vector<ProbeOptima> optima;                    // Depth ≥ Optima
  std::vector<DoubleKernelEstimate> doubleKernel;     // Depth = DoubleKernel
  // fieldAtErOptimum: the estimate at erScale · h_opt(E_r) of each probe (h, field, errors, N_n; the
  // optimum's own flags). At erScale = 1 it is the optimum itself.
  std::vector<Optimum> erAt;
  std::vector<std::vector<ErrorTerms>> modRatio;      // [t][probe]
  Positions positions;                                // StudyNeed::positions: all N, at params.rc
};

struct FieldResult {
  FieldNeed need;
  double medianS = 0.0, minS = 0.0;
  std::uint64_t pairs = 0;
  std::vector<ErrorTerms> probeErrors;  // at studies[0]'s probes
  std::vector<std::uint32_t> probeNeighbours;
  // FieldNeed::perParticle: |ρ_SPH/ρ_exact − 1| and E_r = |e − a|/|e| at every particle (NaN at |e| = 0).
  std::vector<double> densityError, eR;
};

struct Results {
  std::vector<StudyResult> studies;
  std::vector<FieldResult> fields;
  double oracleMedianS = 0.0;     // timeOracle: the sweep to both optima, from scratch
  std::uint64_t oraclePairs = 0;  // its pair work: every pair once for ρ(h), plus Σ_h N_n(h) per probe
  std::size_t threads = 1;
};

// What the workbench has computed since it was made: every stage of every study, plus whole-field work.
struct WorkCounts {
  StageCounts stages;
  int wholeFieldRuns = 0;            // evaluations of the field at all N particles
  std::uint64_t wholeFieldPairs = 0;
  std::size_t probeCurves = 0;       // probes whose E(h) curves were computed
};

// What fulfilling some needs will take: the stages that will run with their estimated times (for a
// ProgressTracker), and the peak of the memory they will add.
struct WorkEstimate {
  std::vector<PlannedStage> plan;
  double seconds = 0.0;
  std::uint64_t bytes = 0;
  std::string what;  // "N = 100000, 90 probes, 458 h values" (several parts joined by "; ")
  std::string text;  // what + ": about 19 s and 1.6 GB"
};

// Cancellation, progress and memory for long work: `cancelled` is polled between stages and inside the
// long ones (sphx/cancel.hpp); `progress` hears every stage (the study's own: "neighbourhoods",
// "densities", …; "whole field" and "timing the sweep" for the timed runs, by run); `started` is told
// the estimate before anything heavy runs; when the estimate exceeds `memoryLimit()`, fulfil throws
// MemoryRefused and computes nothing.
using Cancelled = sphx::Cancelled;
struct Control {
  CancelCheck cancelled;
  ProgressSink progress;
  std::function<void(const WorkEstimate&)> started;
  std::function<MemoryLimit()> memoryLimit;
};

class Workbench {
 public:
  Workbench();
  ~Workbench();
  Workbench(const Workbench&) = delete;
  Workbench& operator=(const Workbench&) = delete;

  // Throws Cancelled when control.cancelled() turns true; what was computed stays cached.
  Results fulfil(const Needs& needs, const Control& control = {});
  // What fulfil(needs) would compute now (it samples and plans the grids, which fulfil reuses).
  WorkEstimate estimate(const Needs& needs);
  WorkCounts counts() const;

 private:
  // N, seed, probes, h values, kernel
  using SampleKey = std::tuple<std::size_t, std::uint64_t, ProbeSpec, std::size_t, KernelKind>;
  static SampleKey keyOf(const StudyParams& p);
  Study& studyFor(const StudyParams& p);
  // Studies of one sample and probe set (N, seed, probes), whatever their grid or kernel: they share the
  // sample and one sort of the probes' neighbourhoods.
  using SiblingKey = std::tuple<std::size_t, std::uint64_t, ProbeSpec>;
  static SiblingKey siblingKey(const StudyParams& p);
  // A cached study of the same sample and probes as p (any grid or kernel), preferring one that holds
  // their sorted neighbourhoods; nullptr if none.
  Study* siblingOf(const StudyParams& p);
  StudyResult runStudy(const StudyNeed& need, const Control& control);
  struct Cached {
    std::unique_ptr<Study> study;
    std::uint64_t used = 0;  // the least recently used is evicted first
  };
  std::map<SampleKey, Cached> m_studies;
  std::uint64_t m_uses = 0;
  // Whole-field runs already made, by their sample (with the run's kernel), probes, γ, K, M, need and
  // repeat: a figure asked for again (a return to the scene, or the kernel-comparison scene under another
  // kernel selection) runs none of them again. Runs with per-particle results are not kept (N-long).
  using FieldKey = std::tuple<SampleKey, double, double, double, FieldNeed::Kind, double, double, double, int>;
  static FieldKey fieldKey(const StudyParams& base, const FieldNeed& f, int repeat);
  bool fieldKept(const StudyParams& base, const FieldNeed& f, int repeat) const;
  std::map<FieldKey, std::pair<FieldResult, std::uint64_t>> m_fields;
  StageCounts m_retired;  // counts of studies dropped from the cache
  int m_wholeFieldRuns = 0;
  std::uint64_t m_wholeFieldPairs = 0;
  std::size_t m_probeCurves = 0;
};

}  // namespace sphx::scenes
