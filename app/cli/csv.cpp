#include "csv.hpp"

#include "table_csv.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <system_error>
#include <vector>

namespace sphx::cli {

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> splitFields(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= line.size(); ++i) {
    if (i == line.size() || line[i] == ',') {
      std::string_view f = trim(line.substr(start, i - start));
      if (f.size() >= 2 && f.front() == '"' && f.back() == '"') f = f.substr(1, f.size() - 2);
      out.push_back(f);
      start = i + 1;
    }
  }
  return out;
}

}  // namespace

Positions readParticlesCsv(const std::filesystem::path& path, const ProgressSink& progress) {
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(name + ": no such file");
  if (std::filesystem::is_directory(path, ec)) throw InputError(name + ": is a directory, not a CSV file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(name + ": cannot be read");

  std::string line;
  std::size_t lineNo = 0;
  std::vector<std::string_view> header;
  std::string headerLine;
  while (std::getline(in, line)) {
    ++lineNo;
    if (lineNo == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
    if (!trim(line).empty()) {
      headerLine = line;
      header = splitFields(headerLine);
      break;
    }
  }
  if (in.bad()) throw InputError(name + ": cannot be read");
  if (header.empty()) throw InputError(name + ": the file is empty (it needs a header line naming x,y,z)");
  int col[3] = {-1, -1, -1};
  const char* names[3] = {"x", "y", "z"};
  for (std::size_t c = 0; c < header.size(); ++c)
    for (int d = 0; d < 3; ++d)
      if (header[c] == names[d]) {
        if (col[d] >= 0)
          throw InputError(name + ":" + std::to_string(lineNo) + ": the header names column '" + names[d] +
                           "' twice");
        col[d] = static_cast<int>(c);
      }
  for (int d = 0; d < 3; ++d)
    if (col[d] < 0)
      throw InputError(name + ":" + std::to_string(lineNo) + ": the header has no column '" + names[d] +
                       "' (a header line naming x,y,z is needed; found '" + std::string(trim(headerLine)) + "')");

  std::vector<double> xyz;
  const double bytes = static_cast<double>(std::filesystem::file_size(path, ec));
  while (std::getline(in, line)) {
    ++lineNo;
    if (progress && lineNo % 16384 == 0 && bytes > 0.0) progress("reading particles", static_cast<double>(in.tellg()) / bytes);
    if (trim(line).empty()) continue;
    const auto fields = splitFields(line);
    const std::string where = name + ":" + std::to_string(lineNo) + ": ";
    if (fields.size() != header.size())
      throw InputError(where + "expected " + std::to_string(header.size()) + " fields as in the header, found " +
                       std::to_string(fields.size()));
    for (int d = 0; d < 3; ++d) {
      std::string_view f = fields[static_cast<std::size_t>(col[d])];
      std::string_view digits = (!f.empty() && f.front() == '+') ? f.substr(1) : f;
      double v = 0.0;
      const auto [end, err] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
      if (f.empty() || err != std::errc() || end != digits.data() + digits.size())
        throw InputError(where + "column '" + names[d] + "': '" + std::string(f) + "' is not a number");
      if (!std::isfinite(v))
        throw InputError(where + "column '" + names[d] + "': '" + std::string(f) + "' is not a finite number");
      xyz.push_back(v);
    }
  }
  if (in.bad()) throw InputError(name + ": read error after line " + std::to_string(lineNo));
  if (xyz.empty()) throw InputError(name + ": no particles (the file has a header but no rows)");
  Positions p(3, static_cast<Eigen::Index>(xyz.size() / 3));
  std::copy(xyz.begin(), xyz.end(), p.data());
  return p;
}

std::string formatNumber(double value) { return scenes::formatNumber(value); }

}  // namespace sphx::cli
