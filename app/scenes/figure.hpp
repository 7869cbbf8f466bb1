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

// An optional 3-D part of a figure (the particles-3d scene): points coloured by a scalar, translucent
// spheres, arrows, a fixed camera and a colour bar. Coordinates are in the figure's own units (r/r_c).
struct ColourScale {
  std::string label;          // the colour bar's title, e.g. "r / r_c"
  double lo = 0.0, hi = 1.0;  // the range the colours span; values outside take the end colours
  bool log = false;
};

struct Points3D {
  std::vector<double> xyz;     // 3 per point
  std::vector<double> scalar;  // one per point (coloured through `scale`), or empty: all `colour`
  Colour colour = Colour::Grey;
  float size = 3.0F;           // in pixels at 1200×800
};

struct Sphere3D {
  std::array<double, 3> centre{};
  double radius = 1.0;
  Colour colour = Colour::Grey;
  double opacity = 0.15;  // 1: opaque
};

struct Arrows3D {
  std::string name;              // legend text
  std::vector<double> base;      // 3 per arrow
  std::vector<double> vector;    // 3 per arrow, in the quantity's own units (∇P/ρ)
  double scale = 1.0;            // drawn length per unit of |vector|
  Colour colour = Colour::Black;
};

struct Camera3D {
  std::array<double, 3> position{0.0, -10.0, 0.0};
  std::array<double, 3> focalPoint{};
  std::array<double, 3> viewUp{0.0, 0.0, 1.0};
  double viewAngle = 30.0;  // degrees, vertical
};

struct Scene3D {
  Points3D points;
  std::optional<ColourScale> scale;  // with points.scalar: its colour bar
  std::vector<Sphere3D> spheres;
  std::vector<Arrows3D> arrows;
  std::vector<std::string> notes;   // short lines in the top-left corner, under the arrow legend
  Camera3D camera;
};

struct Figure {
  std::string title;
  int rows = 1, cols = 1;
  std::vector<Panel> panels;
  std::string footnote;  // parameters, shown small under the panels
  std::optional<Scene3D> scene3d;  // drawn between the title and the footnote, behind any panels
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
// odd point count, a panel outside the figure's grid, or a 3-D part whose arrays do not match (xyz not
// a multiple of 3, scalars not one per point or without a scale, arrows' bases and vectors unequal).
void validate(const Figure& figure);

}  // namespace sphx::scenes
