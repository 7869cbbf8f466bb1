// sphx render: a scene (or a paper-figure preset) rendered off-screen to PNG, with the numbers behind
// it as CSV. Works with no display at all: a private Xvfb is started when $DISPLAY does not answer.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <regex>

#include "atomic_output.hpp"
#include "commands.hpp"
#include "csv.hpp"
#include "options.hpp"
#include "progress.hpp"
#include "presets.hpp"
#include "render.hpp"
#include "scene.hpp"
#include "table_csv.hpp"

namespace sphx::cli {

namespace {

struct RenderArgs {
  std::string scene, preset, method, size = "1200x800", out, data, cost, window, emodChoice, colouring, kernel;
  std::size_t n = 0, perShell = 0, hValues = 0, seed = 0;
  double rc = 0, gamma = 0, ratio = 0, kernelRatio = 0, percent = 0, eta = 0;
  int repeat = 0;
  bool list = false;
  RunOptions run;
};

std::pair<int, int> parseSize(const std::string& s) {
  static const std::regex re(R"((\d{1,5})x(\d{1,5}))");
  std::smatch m;
  if (!std::regex_match(s, m, re)) throw UsageError("--size must look like 1200x800, not '" + s + "'");
  const int w = std::stoi(m[1]), h = std::stoi(m[2]);
  if (w < 16 || h < 16 || w > 8192 || h > 8192) throw UsageError("--size must lie in 16x16 … 8192x8192");
  return {w, h};
}

void runRender(const RenderArgs& a, const CLI::App& cmd) {
  if (a.list) {
    std::cout << "presets from " << scenes::presetDirectory().string() << '\n';
    for (const std::string& s : scenes::sceneNames()) std::cout << "scene  " << s << "  " << scenes::makeScene(s)->description() << '\n';
    for (const std::string& p : scenes::presetNames()) std::cout << "preset " << p << "  " << scenes::loadPreset(p).title << '\n';
    return;
  }
  if (a.out.empty()) throw UsageError("--out FILE.png is required");
  if (a.scene.empty() == a.preset.empty()) throw UsageError("give exactly one of --scene NAME or --preset NAME");
  const auto [w, h] = parseSize(a.size);
  scenes::Preset preset;
  try {
    preset = a.preset.empty() ? scenes::Preset{"", "", a.scene, {}, {}} : scenes::loadPreset(a.preset);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  scenes::SceneParams& p = preset.params;
  auto given = [&](const char* name) { return cmd.count(name) > 0; };
  if (given("--N")) p.n = a.n;
  if (given("--rc")) p.rc = a.rc;
  if (given("--gamma")) p.gamma = a.gamma;
  if (given("--seed")) p.seed = a.seed;
  if (given("--kernel")) p.kernel = kernelOption(a.kernel);
  if (given("--kernel-ratio")) p.ratio = a.kernelRatio;
  if (given("--neighbour-percent")) p.neighbourPercent = a.percent;
  if (given("--eta")) p.eta = a.eta;
  if (given("--per-shell")) p.perShell = a.perShell;
  if (given("--h-values")) p.hValues = a.hValues;
  if (given("--repeat")) p.repeat = a.repeat;
  if (given("--cost")) p.costInPairs = a.cost == "pairs";
  if (given("--colouring")) p.colouring = a.colouring;
  if (given("--nn-window") || given("--emod-choice")) {
    const OptimumOptions o = optimumOptions(given("--nn-window") ? a.window : windowText(p.window),
                                            given("--emod-choice") ? a.emodChoice : modulusChoiceName(p.emodChoice));
    p.window = o.window;
    p.emodChoice = o.modulus;
  }
  std::unique_ptr<scenes::Scene> scene;
  try {
    if (given("--method")) p.method = scenes::parseMethod(a.method);
    if (given("--h-ratio")) scenes::setHOverHopt(p, a.ratio);  // its meaning depends on the method
    scene = scenes::makeScene(preset.scene);
    scenes::validate(p);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  // Both outputs are opened first, so an unwritable path fails before any work.
  AtomicOutput png(a.out);
  std::unique_ptr<AtomicOutput> csv = a.data.empty() ? nullptr : std::make_unique<AtomicOutput>(a.data);
  const std::string display = scenes::ensureDisplay();
  const auto t0 = std::chrono::steady_clock::now();
  scenes::Workbench bench;
  ProgressMeter meter("sphx render", a.run.quiet);
  const RunOptions run = a.run;
  const scenes::Rendered r =
      scenes::runScene(*scene, p, bench, preset.title, meterControl(meter, [run] { return run.limit(); }));
  meter.finish();
  const auto t1 = std::chrono::steady_clock::now();
  const scenes::Image img = scenes::renderFigure(r.figure, w, h);
  const std::vector<std::uint8_t> bytes = scenes::encodePng(img);
  png.stream().write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (csv) scenes::writeCsv(csv->stream(), r.table);
  png.commit();
  if (csv) csv->commit();
  const auto t2 = std::chrono::steady_clock::now();
  std::fprintf(stderr, "sphx render: %s (%dx%d) in %.2f s compute + %.2f s render on %s%s%s\n", a.out.c_str(), w, h,
               std::chrono::duration<double>(t1 - t0).count(), std::chrono::duration<double>(t2 - t1).count(),
               display.c_str(), csv ? ", data in " : "", csv ? a.data.c_str() : "");
}

}  // namespace

void addRenderCommand(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand("render", "Render a scene or a paper-figure preset to PNG (no display needed)");
  cmd->add_option("--scene", args->scene, "Scene: overlay, min-error-profile, shell-stats, error-vs-h, "
                                          "direction-vs-ratio, double-kernel, error-vs-time, particles-3d, kernel-comparison");
  cmd->add_option("--preset", args->preset, "A preset of resources/presets (fig1 … fig13) or a .json file");
  cmd->add_option("--N", args->n, "Particles in the Plummer sample")->check(CLI::Range(100, 2000000));
  cmd->add_option("--rc", args->rc, "Plummer radius r_c (eq. 12)")->transform(positiveReal());
  cmd->add_option("--gamma", args->gamma, "Polytropic exponent gamma, P = K rho^gamma (fractions like 5/3)")
      ->transform(positiveReal());
  cmd->add_option("--seed", args->seed, "Sampler seed");
  cmd->add_option("--method", args->method, "er-optimal, double-kernel, fixed-count or eta-rule");
  cmd->add_option("--h-ratio", args->ratio,
                  "h/h_opt, the explorer's slider: er-optimal evaluates eq. (3) at h/h_opt times each probe's "
                  "optimum, fixed-count and eta-rule at that times their h; for double-kernel it is k = h_dir/h_mod "
                  "(the paper's 2 or 2^(1/3))")
      ->transform(positiveReal());
  cmd->add_option("--kernel-ratio", args->kernelRatio,
                  "k = h_dir/h_mod of every method that has a direction kernel (fixed-count and eta-rule: 1 is a "
                  "single kernel)")
      ->transform(positiveReal());
  cmd->add_option("--neighbour-percent", args->percent, "N_n as % of N for --method fixed-count")
      ->transform(positiveReal());
  cmd->add_option("--eta", args->eta, "eta of --method eta-rule: h = eta (m/rho)^(1/3) (default 1.2)")
      ->transform(positiveReal());
  cmd->add_option("--per-shell", args->perShell, "Probes per shell r/r_c = 0, 1, 2");
  cmd->add_option("--h-values", args->hValues, "Values of h in the sweep grid");
  cmd->add_option("--cost", args->cost, "error-vs-time, kernel-comparison: cost axis 'time' (measured) or 'pairs'")
      ->check(CLI::IsMember({"time", "pairs"}));
  cmd->add_option("--repeat", args->repeat, "error-vs-time, kernel-comparison: timed repetitions per method")->check(CLI::Range(1, 100));
  cmd->add_option("--colouring", args->colouring,
                  "particles-3d: colour the particles by r (r/r_c), grey, density-error (|rho_SPH/rho - 1|) or er "
                  "(E_r); the last two take one whole-field run at --neighbour-percent")
      ->check(CLI::IsMember({"r", "grey", "density-error", "er"}));
  addOptimumOptions(*cmd, args->window, args->emodChoice);
  addKernelOption(*cmd, args->kernel);
  cmd->add_option("--size", args->size, "Image size WxH in pixels")->capture_default_str();
  cmd->add_option("--out", args->out, "Output PNG (written whole or not at all)");
  cmd->add_option("--data", args->data, "Also write the numbers behind the picture as CSV");
  cmd->add_flag("--list", args->list, "List the scenes and presets");
  addRunOptions(*cmd, args->run);
  cmd->callback([args, cmd] { runRender(*args, *cmd); });
}

}  // namespace sphx::cli
