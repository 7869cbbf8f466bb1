#pragma once
// What several scenes share: the study a scene's parameters describe, the SPH estimate each method
// gives at a probe, and the labels, colours and dashes that keep the figures consistent.
#include <string>

#include "scene.hpp"

namespace sphx::scenes {

// The paper's study of the three shells (Sect. 3.1) for these parameters and this method.
StudyParams shellStudy(const SceneParams& p);
// shellStudy at the depth the method needs (the E_r-optimal vector, or the double kernel).
StudyNeed methodNeed(const SceneParams& p);

struct ProbeEstimate {
  Vec3 field = Vec3::Zero();
  ErrorTerms errors{};
  double h = 0.0;          // the h of the modulus (h_mod for the double kernel)
  std::uint32_t nNgb = 0;  // N_n at that h
  std::uint32_t optimumFlags = 0;  // the flags of the optimum behind h (none for a fixed count)
};
// The estimate of `p.method` at probe q of a study made by methodNeed(p).
ProbeEstimate methodEstimate(const SceneParams& p, const StudyResult& r, std::size_t q);
// "E_r-optimal h", "double kernel, k = 2", "N_n = 10 % of N, k = 1" …
std::string methodLabel(const SceneParams& p);

// The optimum flags a figure marks with a cross: the optimum sits at an edge of what was searched, has at
// most two neighbours or every particle inside, lies in the window while the global one does not, or
// the tail bound did not hold.
inline constexpr std::uint32_t kMarkedOptimum = kOptimumAtLowEdge | kOptimumAtHighEdge | kOptimumFewNeighbours |
                                               kOptimumAllInside | kOptimumOutsideWindow | kOptimumUnproven;
// A cross over each point of `line` whose flags carry any of kMarkedOptimum; nothing if none does.
void markFlagged(Panel& panel, const Series& line, const std::vector<std::uint32_t>& flags);

// The probes in order of increasing radius: all of them, or those of shell s (an index into
// ShellProbes::shells).
std::vector<std::size_t> byRadius(const StudyResult& r);
std::vector<std::size_t> shellByRadius(const StudyResult& r, std::size_t s);

std::string shellLabel(double shell);  // "r/r_c ≈ 1 (middle)"
Colour shellColour(std::size_t shell);
Dash shellDash(std::size_t shell);     // the paper's solid, dashed, dot-dashed
std::string fixed(double v, int digits);
std::string gammaText(double gamma);   // 5/3, 7/5, 2 or the decimal
std::string footnote(const SceneParams& p, bool withMethod);
// Percentages of N and errors in %, with NaN kept (undefined values are never plotted).
double percentOf(double count, std::size_t n);

}  // namespace sphx::scenes
