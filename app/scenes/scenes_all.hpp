#pragma once
// The scene factories, one per file in this folder.
#include <memory>

#include "scene.hpp"

namespace sphx::scenes {

std::unique_ptr<Scene> makeOverlayScene();           // figs 3–5
std::unique_ptr<Scene> makeMinErrorProfileScene();   // figs 1–2
std::unique_ptr<Scene> makeShellStatsScene();        // figs 6–8
std::unique_ptr<Scene> makeErrorVsHScene();          // fig 9
std::unique_ptr<Scene> makeDirectionVsRatioScene();  // fig 10
std::unique_ptr<Scene> makeDoubleKernelScene();      // figs 11–13
std::unique_ptr<Scene> makeErrorVsTimeScene();       // new: error against measured run time
std::unique_ptr<Scene> makeParticles3dScene();       // new: the sphere in 3-D, its shells and probe arrows
std::unique_ptr<Scene> makeKernelComparisonScene();  // new: the six kernels on one sample (issue 14)

}  // namespace sphx::scenes
