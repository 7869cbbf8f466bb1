#pragma once
// Presets and sessions: a scene name and its parameters as JSON. The paper's figures live in
// resources/presets/fig1.json … fig13.json; the GUI saves sessions in the same form.
//   {"scene": "overlay", "title": "Fig. 3 …", "params": {"N": 10000, "rc": 0.25, "gamma": "5/3", "kernel": "m4", …}}
// Numbers may be given as JSON numbers or as strings with a fraction ("5/3").
#include <filesystem>
#include <string>
#include <vector>

#include "scene.hpp"

namespace sphx::scenes {

struct Preset {
  std::string name;   // file stem, e.g. "fig3"
  std::string title;  // e.g. "Fig. 3: exact and SPH fields, r_c = 0.25"
  std::string scene;
  SceneParams params;
  std::string caption;  // the paper's caption of the figure (presentation mode shows it), or empty
};

// The folder of the shipped presets: $SPHX_PRESETS if set, else the source tree's resources/presets.
std::filesystem::path presetDirectory();
std::vector<std::string> presetNames();  // sorted as fig1, fig2, …, fig13
// By name (looked up in presetDirectory()) or by path to a .json file. Throws std::invalid_argument
// with the file name and what is wrong (unknown key, bad value, unknown scene, out-of-range value).
Preset loadPreset(const std::string& nameOrPath);
Preset parsePreset(const std::string& json, const std::string& origin);
std::string toJson(const Preset& preset);

}  // namespace sphx::scenes
