#pragma once
// A Figure as VTK props: one vtkChartXY per panel in a context scene, the title and the footnote, laid
// out in pixels for a given window size. The GUI puts renderer() into its own render window; the
// off-screen path (render.hpp) into an off-screen one, so both draw the very same props.
#include <memory>

#include "figure.hpp"

class vtkRenderer;

namespace sphx::scenes {

// How a figure is drawn, beside what it shows: the publication style (dark ink on white, the default and
// what every export and baseline uses), or light ink on a dark ground for a dark desktop; and a font
// scale for a lecture hall (presentation mode).
struct FigureStyle {
  bool dark = false;
  double fontScale = 1.0;  // 0.5 … 3
  bool operator==(const FigureStyle&) const = default;
};

class FigureView {
 public:
  FigureView();
  ~FigureView();
  FigureView(const FigureView&) = delete;
  FigureView& operator=(const FigureView&) = delete;

  // Replaces the shown figure (validated first; throws std::invalid_argument).
  void setFigure(const Figure& figure);
  // Lays the panels out for a window of w × h device pixels; fonts scale with the size.
  void resize(int w, int h);
  void setStyle(const FigureStyle& style);
  const FigureStyle& style() const;
  vtkRenderer* renderer() const;

  // The panel under a device pixel (origin bottom-left) and the data coordinates there, if any.
  struct Hit {
    int panel = -1;
    double x = 0.0, y = 0.0;
  };
  // With a 3-D part (Figure::scene3d): panel 0 and x = the index of the probe whose arrow base lies
  // nearest to the pixel on screen (within about 25 pixels), the order of Scene3D::arrows[0].
  Hit hitTest(int px, int py) const;

  // The 3-D part's camera, moved by the mouse (the GUI): turned about the focal point by a drag of
  // (dx, dy) device pixels, or moved toward it by `factor` (> 1 nearer). No-ops without a 3-D part.
  // A new figure with the same 3-D camera keeps where the mouse left it; a different one resets it.
  bool has3d() const;
  // Marks probe `index` (the order of Scene3D::arrows[0]) with a ring-like halo in the 3-D part, or
  // nothing for an index out of range (kept across figures, checked against each). Returns whether the
  // picture changed: the caller need not redraw a frame that already shows it.
  bool setHighlight(std::size_t index);
  void orbit(double dx, double dy);
  void zoom(double factor);

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

}  // namespace sphx::scenes
