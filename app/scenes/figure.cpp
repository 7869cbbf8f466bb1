#include "figure.hpp"

#include <stdexcept>

namespace sphx::scenes {

std::array<unsigned char, 3> rgb(Colour c) noexcept {
  switch (c) {
    case Colour::Black: return {0, 0, 0};
    case Colour::Orange: return {230, 159, 0};
    case Colour::SkyBlue: return {86, 180, 233};
    case Colour::Green: return {0, 158, 115};
    case Colour::Blue: return {0, 114, 178};
    case Colour::Vermillion: return {213, 94, 0};
    case Colour::Purple: return {204, 121, 167};
    case Colour::Grey: return {140, 140, 140};
  }
  return {0, 0, 0};
}

void DataTable::add(std::vector<std::string> t, std::vector<double> v) {
  if (t.size() != textColumns.size() || v.size() != columns.size())
    throw std::logic_error("DataTable::add: a row does not match the columns");
  text.push_back(std::move(t));
  values.push_back(std::move(v));
}

void validate(const Figure& figure) {
  if (figure.rows < 1 || figure.cols < 1) throw std::invalid_argument("a figure needs at least one row and column");
  for (const Panel& p : figure.panels) {
    if (p.row < 0 || p.row >= figure.rows || p.col < 0 || p.col >= figure.cols)
      throw std::invalid_argument("panel '" + p.title + "' lies outside the figure's grid");
    for (const Series& s : p.series) {
      if (s.x.size() != s.y.size())
        throw std::invalid_argument("series '" + s.name + "' has " + std::to_string(s.x.size()) + " x and " +
                                    std::to_string(s.y.size()) + " y values");
      if (s.kind == Series::Kind::Segments && s.x.size() % 2 != 0)
        throw std::invalid_argument("segment series '" + s.name + "' has an odd number of points");
    }
  }
  if (figure.scene3d) {
    const Scene3D& s = *figure.scene3d;
    if (s.points.xyz.size() % 3 != 0) throw std::invalid_argument("3-D points need three coordinates each");
    if (!s.points.scalar.empty() && s.points.scalar.size() * 3 != s.points.xyz.size())
      throw std::invalid_argument("3-D points need one scalar each, or none");
    if (!s.points.scalar.empty() && !s.scale) throw std::invalid_argument("3-D point scalars need a colour scale");
    if (s.scale && !(s.scale->lo < s.scale->hi && (!s.scale->log || s.scale->lo > 0.0)))
      throw std::invalid_argument("a colour scale needs lo < hi (and lo > 0 on a log scale)");
    for (const Arrows3D& a : s.arrows)
      if (a.base.size() % 3 != 0 || a.base.size() != a.vector.size())
        throw std::invalid_argument("arrows '" + a.name + "' need one base and one vector of three each");
  }
}

}  // namespace sphx::scenes
