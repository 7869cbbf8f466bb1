// Image regression: renders a preset (a paper figure, or a scene case of tests/scenes/cases) at a fixed
// size through the same path as `sphx render`, and compares it with tests/scenes/baselines/NAME.png.
//   image_check NAME PRESET_OR_JSON BASELINE_DIR OUTPUT_DIR
// A pixel differs when some channel differs by more than kChannelTolerance; the test fails when more
// than kMaxDifferingFraction of the pixels differ. A missing baseline writes the output and fails, so a
// new baseline is only ever added by looking at it and copying it in. On failure the output and a
// difference image (differing pixels red) are kept in OUTPUT_DIR.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "image.hpp"
#include "presets.hpp"
#include "render.hpp"
#include "scene.hpp"

namespace {

constexpr int kWidth = 1200, kHeight = 800;
constexpr int kChannelTolerance = 48;           // anti-aliasing and last-digit shifts of a line
constexpr double kMaxDifferingFraction = 0.002;  // 0.2 % of the pixels, about 1900 at 1200×800

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::cerr << "usage: image_check NAME PRESET_OR_JSON BASELINE_DIR OUTPUT_DIR\n";
    return 2;
  }
  const std::string name = argv[1];
  const std::filesystem::path baseline = std::filesystem::path(argv[3]) / (name + ".png");
  const std::filesystem::path outDir = argv[4];
  std::filesystem::create_directories(outDir);
  const std::filesystem::path actualPath = outDir / (name + ".png");
  const std::filesystem::path diffPath = outDir / (name + ".diff.png");
  try {
    const sphx::scenes::Preset preset = sphx::scenes::loadPreset(argv[2]);
    sphx::scenes::Workbench bench;
    const auto rendered = sphx::scenes::runScene(*sphx::scenes::makeScene(preset.scene), preset.params, bench, preset.title);
    const sphx::scenes::Image actual = sphx::scenes::renderFigure(rendered.figure, kWidth, kHeight);
    if (!std::filesystem::exists(baseline)) {
      sphx::scenes::writePng(actualPath, actual);
      std::cerr << name << ": no baseline " << baseline << "; wrote " << actualPath
                << ". Look at it, and if it is right, copy it to the baseline.\n";
      return 1;
    }
    const sphx::scenes::ImageDiff d = sphx::scenes::compareImages(sphx::scenes::readPng(baseline), actual, kChannelTolerance);
    std::printf("%s: %zu of %zu pixels differ by more than %d (%.4f %%, limit %.2f %%), largest channel difference %d\n",
                name.c_str(), d.differing, d.total, kChannelTolerance, 100.0 * d.fraction(), 100.0 * kMaxDifferingFraction,
                d.maxChannelDiff);
    if (!d.sameSize || d.fraction() > kMaxDifferingFraction) {
      sphx::scenes::writePng(actualPath, actual);
      if (d.sameSize) sphx::scenes::writePng(diffPath, d.diff);
      std::cerr << name << ": differs from " << baseline << "; output kept in " << actualPath
                << (d.sameSize ? " and differences in " + diffPath.string() : std::string(" (size differs)")) << '\n';
      return 1;
    }
    std::filesystem::remove(actualPath);
    std::filesystem::remove(diffPath);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << name << ": " << e.what() << '\n';
    return 1;
  }
}
