#pragma once
// RGB images, PNG encoding and the per-pixel comparison the image-regression tests use.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace sphx::scenes {

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // row-major from the top row, 3 bytes per pixel
};

std::vector<std::uint8_t> encodePng(const Image& image);
// Writes the PNG to `path` directly (for private folders and test output; user-facing outputs go
// through a temporary file and a rename). Throws std::runtime_error naming the path.
void writePng(const std::filesystem::path& path, const Image& image);
// Throws std::runtime_error naming the file if it cannot be read as a PNG.
Image readPng(const std::filesystem::path& path);

struct ImageDiff {
  bool sameSize = false;
  std::size_t differing = 0;   // pixels where some channel differs by more than the tolerance
  std::size_t total = 0;
  int maxChannelDiff = 0;
  Image diff;                  // differing pixels in red over a faded copy of the expected image
  double fraction() const { return total == 0 ? 1.0 : static_cast<double>(differing) / static_cast<double>(total); }
};
ImageDiff compareImages(const Image& expected, const Image& actual, int channelTolerance);

}  // namespace sphx::scenes
