#pragma once
// A scene is one of the paper's figures (or a new one) as an object: it declares which particles and
// which results it needs, the workbench computes exactly that, and the scene builds its figure and the
// table behind it from those results alone.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "figure.hpp"
#include "workbench.hpp"

namespace sphx::scenes {

// How the SPH vector of a probe is obtained.
enum class Method : std::uint8_t {
  ErOptimal,     // the E_r-minimising h of each probe (the paper's figs 3–8)
  DoubleKernel,  // modulus at the E_mod-optimal h_mod, direction at h_dir = k·h_mod (figs 11–13)
  FixedCount,    // modulus at the h giving N_n % of N neighbours, direction at k times it (k = 1: usual SPH)
  EtaRule,       // modulus at the η rule's h = η (m/ρ)^{1/3} (GADGET, SWIFT, Phantom), direction at k times it
};
std::string methodName(Method m);
Method parseMethod(const std::string& name);  // throws std::invalid_argument listing the names

// The kernel as a figure's footnote names it: "cubic-spline kernel" for M4 (the paper's words),
// "quartic-spline kernel M5", "Wendland C2 kernel", …
std::string kernelLabel(KernelKind k);

struct SceneParams {
  std::size_t n = 10000;
  double rc = 0.25;
  double gamma = 5.0 / 3.0;
  std::uint64_t seed = 1;
  // The smoothing kernel of every study and whole-field run of the scene (sphx/kernel.hpp).
  KernelKind kernel = KernelKind::M4;
  Method method = Method::ErOptimal;
  double ratio = 2.0;             // k = h_dir / h_mod (the GUI's h/h_opt for the double kernel)
  // t = h/h_opt for every other method: the E_r-optimal method evaluates eq. (3) at t·h_opt(E_r), the
  // fixed-count and η rules at t times their h (h_dir = k times that). 1: the method's own h.
  double hRatio = 1.0;
  double neighbourPercent = 10.0;  // N_n as % of N for Method::FixedCount
  double eta = 1.2;               // η for Method::EtaRule
  std::size_t perShell = 30;      // probes per shell r/r_c = 0, 1, 2
  std::size_t spread = 100;       // probes spread in radius (min-error-profile)
  std::size_t curveProbes = 10;   // particles whose E(h) curves are drawn (error-vs-h)
  std::size_t hValues = 200;
  std::vector<double> gammas = {7.0 / 5.0, 2.0};  // one curve each (min-error-profile)
  std::vector<double> rcs = {0.25, 0.5, 1.0};     // one panel each (direction-vs-ratio)
  // error-vs-time: the cost axis is the measured median run time, or (for reproducible pictures)
  // the number of kernel-pair evaluations, which the run time follows.
  bool costInPairs = false;
  int repeat = 5;                 // timed repetitions (error-vs-time)
  NeighbourWindow window;         // the optima are taken over N_n in [lo, hi] % of N (default: every h)
  ModulusChoice emodChoice = ModulusChoice::NearestEr;  // which crossing |a| = |e| is the E_mod optimum
  // particles-3d: what colours the particles. "r" (r/r_c) and "grey" need no field; "density-error"
  // (|ρ_SPH/ρ_exact − 1|) and "er" (E_r) take one whole-field run at N_n = neighbourPercent % of N.
  std::string colouring = "r";
};

// Throws std::invalid_argument naming the first value out of range.
void validate(const SceneParams& p);

// The explorer's h/h_opt slider and `sphx render --h-ratio`: for the double kernel it is k = h_dir/h_mod
// (the paper's h/h_opt of the direction), for every other method t = hRatio.
double hOverHopt(const SceneParams& p);
void setHOverHopt(SceneParams& p, double value);
std::string hOverHoptLabel(Method m);  // "k = h_dir/h_mod" or "h/h_opt"

// One probe as the explorer shows it when it is hovered or selected: its numbers at the scene's h and
// its E(h) curves.
struct ProbeInfo {
  ParticleId id = 0;
  double rOverRc = 0.0;
  std::string shell;                 // "r/r_c ≈ 1 (middle)" or empty
  double h = 0.0;                    // the h the scene uses (h_opt, or h_mod)
  std::uint32_t nNgb = 0;
  ErrorTerms errors{};
  std::vector<double> hGrid, eR, eMod, eDir;  // the sweep's curves (the evaluated grid)
  double hOptEr = 0.0, hOptEmod = 0.0;  // within the window
  std::uint32_t optimumFlags = 0;       // of the E_r optimum within the window
  bool windowed = false;                // the optima are taken over a window of N_n
  Optimum global;                       // the E_r optimum over every h > 0
};
// A point of a panel that stands for a probe: hovering near it selects the probe.
struct Anchor {
  int panel = 0;
  double x = 0.0;         // probes line up along x in every panel that has them
  std::size_t probe = 0;  // index into Rendered::probes
};

// A panel that follows the probe under the mouse (kernel-comparison's E_r against N_n): it keeps its
// first `keep` series and shows after them the series of the probe linked (one list per probe of
// Rendered::probes, each of the same kinds, so a new probe only replaces data), with that probe's title.
struct LinkedPanel {
  int panel = 0;
  std::size_t keep = 0;
  std::vector<std::string> titles;           // per probe; empty: the panel keeps its title
  std::vector<std::vector<Series>> byProbe;  // per probe
};

struct Rendered {
  Figure figure;
  DataTable table;
  std::vector<ProbeInfo> probes;
  std::vector<Anchor> anchors;
  std::vector<LinkedPanel> linked;
  std::size_t linkedProbe = static_cast<std::size_t>(-1);  // the probe the linked panels show
};
// Shows probe q (an index into r.probes) in every linked panel of r.figure; false (and no change) when r
// has none, q is out of range or shown already. The explorer calls it for the probe under the mouse.
bool linkProbe(Rendered& r, std::size_t q);
class Scene {
 public:
  virtual ~Scene() = default;
  virtual std::string name() const = 0;
  virtual std::string description() const = 0;
  // What the scene needs for these parameters; nothing else gets computed.
  virtual Needs needs(const SceneParams& p) const = 0;
  // Builds the figure, its table and its probes from the fulfilled needs (computes nothing new).
  virtual void build(const SceneParams& p, const Results& r, Rendered& out) const = 0;
};

// Every scene, in the order the GUI lists them.
std::vector<std::string> sceneNames();
// Throws std::invalid_argument for an unknown name, listing the known ones.
std::unique_ptr<Scene> makeScene(const std::string& name);

// The probe whose anchor in `panel` is nearest to x, within `radius` (in data units of x); kNoProbe
// if none.
std::size_t nearestProbe(const Rendered& r, int panel, double x, double radius);
inline constexpr std::size_t kNoProbe = static_cast<std::size_t>(-1);

// E_mod below this (relative) is rounding: at an E_mod-optimal h, |a| − |e| sits at a root, and the
// sums' rounding (about 1e-12 relative) is all that remains. Plots and readouts show it as "< 1e-9".
inline constexpr double kEmodRoundingFloor = 1e-9;
// The ProbeInfo of probe q of a study result, with the errors `e` at the scene's h.
ProbeInfo probeInfo(const StudyResult& r, std::size_t q, double rc, const std::string& shell, double h,
                    std::uint32_t nNgb, const ErrorTerms& e);
// validate(p), needs, fulfil on the workbench, build: the whole path from parameters to a figure.
// A non-empty title replaces the scene's own (a preset's "Fig. 3: …").
// `control` lets a caller cancel between stages (Cancelled is thrown) and follow progress.
Rendered runScene(const Scene& scene, const SceneParams& p, Workbench& bench, const std::string& title = "",
                  const Control& control = {});

}  // namespace sphx::scenes
