#include "vtk_view.hpp"

#include <QMouseEvent>
#include <QOpenGLContext>
#include <QOpenGLExtraFunctions>
#include <QSurfaceFormat>
#include <vtkCallbackCommand.h>
#include <vtkCommand.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkNew.h>
#include <vtkOpenGLFramebufferObject.h>
#include <vtkOpenGLState.h>
#include <vtkRenderer.h>

#include <cstdlib>

namespace sphx::gui {

void prepareQtForVtk() {
  // GLEW inside VTK fails on EGL/Wayland: use xcb unless the user chose otherwise.
  if (std::getenv("QT_QPA_PLATFORM") == nullptr) qputenv("QT_QPA_PLATFORM", "xcb");
  QSurfaceFormat fmt;
  fmt.setRenderableType(QSurfaceFormat::OpenGL);
  fmt.setVersion(3, 2);
  fmt.setProfile(QSurfaceFormat::CoreProfile);
  fmt.setSwapBehavior(QSurfaceFormat::DoubleBuffer);
  fmt.setRedBufferSize(8);
  fmt.setGreenBufferSize(8);
  fmt.setBlueBufferSize(8);
  fmt.setDepthBufferSize(24);
  fmt.setStencilBufferSize(8);
  fmt.setAlphaBufferSize(8);
  fmt.setSamples(0);  // as the off-screen window: no multisampling, so the pixels match
  QSurfaceFormat::setDefaultFormat(fmt);
}

struct VtkView::Impl {
  vtkNew<vtkGenericOpenGLRenderWindow> window;
  scenes::FigureView figure;
  bool hasFigure = false;
  std::vector<unsigned long> observers;
};

VtkView::VtkView(QWidget* parent) : QOpenGLWidget(parent), m_impl(std::make_unique<Impl>()) {
  setMouseTracking(true);
  setMinimumSize(320, 240);
  m_impl->window->SetMultiSamples(0);
  m_impl->window->SetFrameBlitModeToNoBlit();
  m_impl->window->AddRenderer(m_impl->figure.renderer());
  for (const unsigned long ev : {vtkCommand::WindowMakeCurrentEvent, vtkCommand::WindowIsCurrentEvent,
                                 vtkCommand::WindowFrameEvent})
    m_impl->observers.push_back(m_impl->window->AddObserver(ev, this, &VtkView::onWindowEvent));
}

VtkView::~VtkView() {
  makeCurrent();
  for (const unsigned long id : m_impl->observers) m_impl->window->RemoveObserver(id);
  m_impl->window->Finalize();
  m_impl->window->SetReadyForRendering(false);
  doneCurrent();
}

void VtkView::onWindowEvent(vtkObject*, unsigned long event, void* callData) {
  switch (event) {
    case vtkCommand::WindowMakeCurrentEvent:
      // Not QOpenGLWidget::makeCurrent(): that re-binds Qt's framebuffer behind VTK's state cache.
      if (context() != nullptr) context()->makeCurrent(context()->surface());
      break;
    case vtkCommand::WindowIsCurrentEvent:
      *static_cast<bool*>(callData) = context() != nullptr && QOpenGLContext::currentContext() == context();
      break;
    case vtkCommand::WindowFrameEvent:
      break;  // paintGL blits the frame itself
    default:
      break;
  }
}

void VtkView::setFigure(const scenes::Figure& figure) {
  m_impl->figure.setFigure(figure);
  m_impl->hasFigure = true;
  const qreal dpr = devicePixelRatioF();
  m_impl->figure.resize(static_cast<int>(width() * dpr), static_cast<int>(height() * dpr));
  update();
}

void VtkView::initializeGL() {
  m_impl->window->SetReadyForRendering(true);
  m_impl->window->SetOwnContext(false);
  m_impl->window->OpenGLInitContext();
}

void VtkView::resizeGL(int w, int h) {
  const qreal dpr = devicePixelRatioF();
  const int pw = static_cast<int>(w * dpr), ph = static_cast<int>(h * dpr);
  m_impl->window->SetSize(pw, ph);
  // The figure scales its fonts and margins with the device-pixel size itself (as `sphx render` does
  // at that size), so VTK's DPI stays at 72: raising it too would scale the text twice.
  m_impl->figure.resize(pw, ph);
}

void VtkView::paintGL() {
  vtkOpenGLState* state = m_impl->window->GetState();
  state->Reset();
  state->Push();
  m_impl->window->Render();
  QOpenGLExtraFunctions* f = context()->extraFunctions();
  const int* size = m_impl->window->GetSize();
  f->glBindFramebuffer(GL_DRAW_FRAMEBUFFER, defaultFramebufferObject());
  const GLenum bufs[1] = {GL_COLOR_ATTACHMENT0};
  f->glDrawBuffers(1, bufs);
  m_impl->window->BlitDisplayFramebuffer(0, 0, 0, size[0], size[1], 0, 0, size[0], size[1], GL_COLOR_BUFFER_BIT,
                                         GL_NEAREST);
  // Force alpha to 1 so the widget never blends with what lies behind it.
  f->glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_TRUE);
  f->glClearColor(0.0F, 0.0F, 0.0F, 1.0F);
  f->glClear(GL_COLOR_BUFFER_BIT);
  f->glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  state->Pop();
  emit framePainted();
}

scenes::FigureView::Hit VtkView::hitAt(const QPoint& pos) const {
  const qreal dpr = devicePixelRatioF();
  const int px = static_cast<int>(pos.x() * dpr);
  const int py = static_cast<int>((height() - pos.y()) * dpr);  // VTK's origin is bottom-left
  return m_impl->figure.hitTest(px, py);
}

void VtkView::mouseMoveEvent(QMouseEvent* e) {
  const auto hit = hitAt(e->position().toPoint());
  if (hit.panel >= 0) emit hovered(hit.panel, hit.x, hit.y);
  QOpenGLWidget::mouseMoveEvent(e);
}

void VtkView::mousePressEvent(QMouseEvent* e) {
  const auto hit = hitAt(e->position().toPoint());
  if (hit.panel >= 0) emit clicked(hit.panel, hit.x, hit.y);
  QOpenGLWidget::mousePressEvent(e);
}

}  // namespace sphx::gui
