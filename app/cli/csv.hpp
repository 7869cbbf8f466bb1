#pragma once
// Particle CSV input and number formatting for CSV output.
#include <filesystem>
#include <stdexcept>
#include <string>

#include "sphx/cancel.hpp"
#include "sphx/types.hpp"

namespace sphx::cli {

// Bad input; the message names the file and, where there is one, the line.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Reads a CSV with a header line naming at least the columns x, y and z (any order; other columns are
// ignored). Blank lines are skipped; CRLF line ends and a UTF-8 byte-order mark are accepted. Every
// value must be a finite number. Throws InputError for a missing, unreadable, empty or malformed file.
// `progress` hears "reading particles" and the fraction of the file read.
Positions readParticlesCsv(const std::filesystem::path& path, const ProgressSink& progress = {});

// A double with 17 significant digits (round-trips exactly); NaN is written "nan".
std::string formatNumber(double value);

}  // namespace sphx::cli
