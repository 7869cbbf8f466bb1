#pragma once
// The main view: a scene's VTK props drawn by a vtkGenericOpenGLRenderWindow into Qt's OpenGL context
// (VTK's Qt module is Qt5-only here; see shared/design/PLATFORM.md). It draws the same FigureView that
// `sphx render` draws off-screen, so the pixels match.
//
// The GL surface is a QOpenGLWindow of its own inside a window container, not a QOpenGLWidget: a
// QOpenGLWidget makes Qt recompose the whole main window through OpenGL on every repaint of any
// widget (a slider, the status bar), and in software GL (Mesa llvmpipe, the usual case on the test
// machines) that cost 10-25 ms per slider move before the new frame could even be handled. Here the
// widgets repaint as plain raster and the view presents only its own pixels.
#include <QImage>
#include <QWidget>
#include <memory>

#include "figure.hpp"
#include "vtk_figure.hpp"

namespace sphx::gui {

class VtkWindow;

class VtkView : public QWidget {
  Q_OBJECT
 public:
  explicit VtkView(QWidget* parent = nullptr);
  ~VtkView() override;

  void setFigure(const scenes::Figure& figure);
  // Dark or publication style, and the font scale of presentation mode (scenes::FigureStyle).
  void setStyle(const scenes::FigureStyle& style);
  const scenes::FigureStyle& style() const;
  // The selected probe, marked in a 3-D figure (FigureView::setHighlight).
  void setHighlight(std::size_t index);
  bool has3d() const;
  // Draws the current figure again at the next frame.
  void redraw();
  // The current figure rendered into an image of the view's size in device pixels (empty before the
  // view is first shown).
  QImage grabFramebuffer();
  // The pixels the window system shows for the view now (read back from the screen).
  QImage presentedFrame() const;
  // The GL surface itself, which receives the mouse events.
  QWindow* surface() const;

 signals:
  void framePainted();                           // after every frame is presented
  // Mouse moves over a panel; over a 3-D figure (which turns under a left drag and zooms with the
  // wheel), near a probe's arrow: panel 0 and x = the probe's index (FigureView::hitTest).
  void hovered(int panel, double x, double y);
  void clicked(int panel, double x, double y);

 private:
  VtkWindow* m_window;  // owned by its window container, a child of this widget
};

// Call before constructing QApplication: the OpenGL 3.2 core format VTK needs and the xcb platform.
void prepareQtForVtk();

}  // namespace sphx::gui
