#pragma once
// The main view: a QOpenGLWidget that shows a scene's VTK props through a vtkGenericOpenGLRenderWindow
// drawing into Qt's context (VTK's Qt module is Qt5-only here; see shared/design/PLATFORM.md). It draws
// the same FigureView that `sphx render` draws off-screen, so the pixels match.
#include <QOpenGLWidget>
#include <memory>

#include "figure.hpp"
#include "vtk_figure.hpp"

class vtkGenericOpenGLRenderWindow;
class vtkObject;

namespace sphx::gui {

class VtkView : public QOpenGLWidget {
  Q_OBJECT
 public:
  explicit VtkView(QWidget* parent = nullptr);
  ~VtkView() override;

  void setFigure(const scenes::Figure& figure);
  // The panel and data coordinates under a widget position (logical pixels, origin top-left).
  scenes::FigureView::Hit hitAt(const QPoint& pos) const;

 signals:
  void framePainted();                           // after every paintGL
  void hovered(int panel, double x, double y);   // mouse moves over a panel
  void clicked(int panel, double x, double y);

 protected:
  void initializeGL() override;
  void resizeGL(int w, int h) override;
  void paintGL() override;
  void mouseMoveEvent(QMouseEvent* e) override;
  void mousePressEvent(QMouseEvent* e) override;

 private:
  void onWindowEvent(vtkObject* caller, unsigned long event, void* callData);
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

// Call before constructing QApplication: the OpenGL 3.2 core format VTK needs and the xcb platform.
void prepareQtForVtk();

}  // namespace sphx::gui
