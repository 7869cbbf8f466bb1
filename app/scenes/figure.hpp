#pragma once
// A figure as plain data: panels of labelled series, with no VTK in sight. Scenes fill it from study
// results; vtk_figure.hpp turns it into VTK props, and the same figure is shown in the window and
// written by `sphx render`, so the two show the same pixels.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace sphx::scenes {

// Okabe & Ito's colour-blind-safe palette (Okabe & Ito 2008), without the yellow that vanishes on white.
enum class Colour : std::uint8_t { Black, Orange, SkyBlue, Green, Blue, Vermillion, Purple, Grey };
std::array<unsigned char, 3> rgb(Colour c) noexcept;

enum class Dash : std::uint8_t { Solid, Dashed, DashDot, Dotted };
enum class Marker : std::uint8_t { Circle, Cross };  // Points: a filled circle, or a cross (a flagged value)

struct Series {
  enum class Kind : std::uint8_t {
    Line,      // a polyline through the points
    Points,    // markers only
    Segments,  // independent segments between points 0–1, 2–3, … (arrows, error bars)
  };
  std::string name;        // legend text; empty keeps it out of the legend
  Kind kind = Kind::Line;
  std::vector<double> x, y;
  Colour colour = Colour::Black;
  Dash dash = Dash::Solid;
  float width = 2.0F;      // line width or marker size, in pixels at 1200×800
  Marker marker = Marker::Circle;
};

struct Axis {
  std::string label;       // with symbol and unit, e.g. "h / r_c"
  bool log = false;
  std::optional<std::array<double, 2>> range;  // fixed range; otherwise fitted to the data
  bool visible = true;
  std::vector<double> ticks;  // where the tick labels go (linear axes); empty: chosen by VTK
  // A log axis's smallest value: data below it (0 included) are drawn at it. For errors that only
  // rounding separates from 0, so that the plot shows no digits of noise.
  std::optional<double> floor;
};

enum class Corner : std::uint8_t { TopRight, TopLeft, BottomLeft, BottomRight };

struct Panel {
  std::string title;
  Axis x, y;
  std::vector<Series> series;
  bool legend = false;
  Corner legendCorner = Corner::TopRight;  // inside the plot area
  bool equalAspect = false;  // one unit of x is as long as one unit of y on screen (vector overlays)
  // Position in the figure's grid: row 0 is the top row.
  int row = 0, col = 0;
};

struct Figure {
  std::string title;
  int rows = 1, cols = 1;
  std::vector<Panel> panels;
  std::string footnote;  // parameters, shown small under the panels
};

// The numbers behind a figure, for --data and the GUI's CSV export: one row per record, all columns
// numeric except the optional leading text columns.
struct DataTable {
  std::vector<std::string> textColumns;
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> text;  // per row, one entry per text column
  std::vector<std::vector<double>> values;     // per row, one entry per numeric column
  void add(std::vector<std::string> t, std::vector<double> v);
};

// Throws std::invalid_argument for a series whose x and y differ in length, a Segments series with an
// odd point count, or a panel outside the figure's grid.
void validate(const Figure& figure);

}  // namespace sphx::scenes
