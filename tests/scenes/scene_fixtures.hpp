#pragma once
// What the display-free scene tests share: small parameters that every scene takes quickly, and one call
// from a scene's name to its figure.
#include "scene.hpp"

namespace sphx::scenes {

inline SceneParams small() {
  SceneParams p;
  p.n = 3000;
  p.perShell = 10;
  p.hValues = 60;
  p.spread = 20;
  p.curveProbes = 4;
  p.repeat = 1;
  p.costInPairs = true;
  return p;
}

inline Rendered run(const std::string& name, const SceneParams& p, Workbench& bench) {
  return runScene(*makeScene(name), p, bench);
}

}  // namespace sphx::scenes
