#include "table_csv.hpp"

#include <charconv>
#include <cmath>

namespace sphx::scenes {

std::string formatNumber(double value) {
  if (std::isnan(value)) return "nan";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, value, std::chars_format::general, 17);
  return {buf, res.ptr};
}

void writeCsv(std::ostream& os, const DataTable& t) {
  bool first = true;
  auto cell = [&](const std::string& s) {
    os << (first ? "" : ",") << s;
    first = false;
  };
  for (const auto& c : t.textColumns) cell(c);
  for (const auto& c : t.columns) cell(c);
  os << '\n';
  for (std::size_t r = 0; r < t.values.size(); ++r) {
    first = true;
    for (const auto& v : t.text[r]) cell(v);
    for (const double v : t.values[r]) cell(formatNumber(v));
    os << '\n';
  }
}

}  // namespace sphx::scenes
