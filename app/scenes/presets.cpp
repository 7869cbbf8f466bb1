#include "presets.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace sphx::scenes {

namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& origin, const std::string& what) {
  throw std::invalid_argument(origin + ": " + what);
}

double number(const json& v, const std::string& origin, const std::string& key) {
  if (v.is_number()) return v.get<double>();
  if (v.is_string()) {
    const std::string s = v.get<std::string>();
    const auto slash = s.find('/');
    try {
      std::size_t used = 0;
      if (slash == std::string::npos) {
        const double x = std::stod(s, &used);
        if (used == s.size()) return x;
      } else {
        const std::string a = s.substr(0, slash), b = s.substr(slash + 1);
        std::size_t ua = 0, ub = 0;
        const double x = std::stod(a, &ua), y = std::stod(b, &ub);
        if (ua == a.size() && ub == b.size() && y != 0.0) return x / y;
      }
    } catch (const std::exception&) {
    }
  }
  fail(origin, "'" + key + "' must be a number or a fraction like \"5/3\", not " + v.dump());
}

std::size_t count(const json& v, const std::string& origin, const std::string& key) {
  const double x = number(v, origin, key);
  if (!(x >= 0.0) || x != std::floor(x) || x > 1e12) fail(origin, "'" + key + "' must be a whole number >= 0");
  return static_cast<std::size_t>(x);
}

std::vector<double> numbers(const json& v, const std::string& origin, const std::string& key) {
  if (!v.is_array()) fail(origin, "'" + key + "' must be a list of numbers");
  std::vector<double> out;
  for (const json& x : v) out.push_back(number(x, origin, key));
  return out;
}

// A string value read by `parse` (which throws std::invalid_argument saying what is wrong).
template <class Parse>
auto parsedString(const json& v, const std::string& origin, const std::string& key, Parse&& parse) {
  if (!v.is_string()) fail(origin, "'" + key + "' must be a string");
  try {
    return parse(v.get<std::string>());
  } catch (const std::invalid_argument& e) {
    fail(origin, e.what());
  }
}

SceneParams paramsFrom(const json& j, const std::string& origin) {
  if (!j.is_object()) fail(origin, "'params' must be an object");
  SceneParams p;
  for (const auto& [key, v] : j.items()) {
    if (key == "N") p.n = count(v, origin, key);
    else if (key == "rc") p.rc = number(v, origin, key);
    else if (key == "gamma") p.gamma = number(v, origin, key);
    else if (key == "seed") p.seed = count(v, origin, key);
    else if (key == "kernel") p.kernel = parsedString(v, origin, key, parseKernel);
    else if (key == "method") p.method = parsedString(v, origin, key, parseMethod);
    else if (key == "ratio") p.ratio = number(v, origin, key);
    else if (key == "h_ratio") p.hRatio = number(v, origin, key);
    else if (key == "neighbour_percent") p.neighbourPercent = number(v, origin, key);
    else if (key == "eta") p.eta = number(v, origin, key);
    else if (key == "per_shell") p.perShell = count(v, origin, key);
    else if (key == "spread") p.spread = count(v, origin, key);
    else if (key == "curve_probes") p.curveProbes = count(v, origin, key);
    else if (key == "h_values") p.hValues = count(v, origin, key);
    else if (key == "gammas") p.gammas = numbers(v, origin, key);
    else if (key == "rcs") p.rcs = numbers(v, origin, key);
    else if (key == "cost") {
      if (v != "time" && v != "pairs") fail(origin, "'cost' must be \"time\" or \"pairs\"");
      p.costInPairs = v == "pairs";
    } else if (key == "nn_window") p.window = parsedString(v, origin, key, parseNeighbourWindow);
    else if (key == "emod_choice") p.emodChoice = parsedString(v, origin, key, parseModulusChoice);
    else if (key == "colouring") {
      if (!v.is_string()) fail(origin, "'colouring' must be a string");
      p.colouring = v.get<std::string>();
    } else if (key == "repeat") p.repeat = static_cast<int>(std::min<std::size_t>(count(v, origin, key), 1000));
    else fail(origin, "unknown parameter '" + key + "'");
  }
  try {
    validate(p);
  } catch (const std::invalid_argument& e) {
    fail(origin, e.what());
  }
  return p;
}

}  // namespace

std::filesystem::path presetDirectory() {
  if (const char* d = std::getenv("SPHX_PRESETS"); d != nullptr && *d != '\0') return d;
  // Installed: <prefix>/bin/sphx finds <prefix>/share/sphx/presets, wherever the prefix was moved.
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path installed = exe.parent_path().parent_path() / SPHX_INSTALLED_PRESETS;
    if (std::filesystem::is_directory(installed, ec)) return installed;
  }
  return SPHX_PRESET_DIR;  // the build tree: the source's presets
}

std::vector<std::string> presetNames() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(presetDirectory(), ec))
    if (e.path().extension() == ".json") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) {
    return a.size() != b.size() ? a.size() < b.size() : a < b;  // fig2 before fig10
  });
  return names;
}

Preset parsePreset(const std::string& text, const std::string& origin) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    fail(origin, std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object()) fail(origin, "expected a JSON object");
  Preset p;
  for (const auto& [key, v] : j.items())
    if (key != "scene" && key != "title" && key != "caption" && key != "params" && key != "name")
      fail(origin, "unknown key '" + key + "'");
  if (!j.contains("scene") || !j["scene"].is_string()) fail(origin, "missing 'scene' (a scene name)");
  p.scene = j["scene"].get<std::string>();
  try {
    (void)makeScene(p.scene);  // its message lists the known scenes
  } catch (const std::invalid_argument& e) {
    fail(origin, e.what());
  }
  if (j.contains("caption")) {
    if (!j["caption"].is_string()) fail(origin, "'caption' must be a string");
    p.caption = j["caption"].get<std::string>();
  }
  if (j.contains("title")) {
    if (!j["title"].is_string()) fail(origin, "'title' must be a string");
    p.title = j["title"].get<std::string>();
  }
  if (j.contains("name") && j["name"].is_string()) p.name = j["name"].get<std::string>();
  p.params = j.contains("params") ? paramsFrom(j["params"], origin) : SceneParams{};
  return p;
}

Preset loadPreset(const std::string& nameOrPath) {
  std::filesystem::path path(nameOrPath);
  if (path.extension() != ".json") path = presetDirectory() / (nameOrPath + ".json");
  std::ifstream in(path);
  if (!in) {
    std::string known;
    for (const std::string& n : presetNames()) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("no preset '" + nameOrPath + "' (" + path.string() + " cannot be read; known: " +
                                known + ")");
  }
  std::stringstream ss;
  ss << in.rdbuf();
  Preset p = parsePreset(ss.str(), path.string());
  if (p.name.empty()) p.name = path.stem().string();
  return p;
}

std::string toJson(const Preset& preset) {
  const SceneParams& p = preset.params;
  json params = {{"N", p.n},
                 {"rc", p.rc},
                 {"gamma", p.gamma},
                 {"seed", p.seed},
                 {"kernel", kernelName(p.kernel)},
                 {"method", methodName(p.method)},
                 {"ratio", p.ratio},
                 {"h_ratio", p.hRatio},
                 {"neighbour_percent", p.neighbourPercent},
                 {"eta", p.eta},
                 {"per_shell", p.perShell},
                 {"spread", p.spread},
                 {"curve_probes", p.curveProbes},
                 {"h_values", p.hValues},
                 {"gammas", p.gammas},
                 {"rcs", p.rcs},
                 {"cost", p.costInPairs ? "pairs" : "time"},
                 {"repeat", p.repeat},
                 {"nn_window", windowText(p.window)},
                 {"emod_choice", modulusChoiceName(p.emodChoice)},
                 {"colouring", p.colouring}};
  json j = {{"scene", preset.scene}, {"params", params}};
  if (!preset.title.empty()) j["title"] = preset.title;
  if (!preset.caption.empty()) j["caption"] = preset.caption;
  if (!preset.name.empty()) j["name"] = preset.name;
  return j.dump(2) + "\n";
}

}  // namespace sphx::scenes
