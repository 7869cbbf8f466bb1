#include "vtk_view.hpp"

#include <QMouseEvent>
#include <QOpenGLContext>
#include <QOpenGLExtraFunctions>
#include <QOpenGLFramebufferObject>
#include <QOpenGLWindow>
#include <QPixmap>
#include <QScreen>
#include <QSurfaceFormat>
#include <QVBoxLayout>
#include <QWheelEvent>
#include <vtkCallbackCommand.h>
#include <vtkCommand.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkNew.h>
#include <vtkOpenGLState.h>
#include <vtkRenderer.h>

#include <cmath>
#include <cstdlib>
#include <functional>

namespace sphx::gui {

void prepareQtForVtk() {
  // GLEW inside VTK fails on EGL/Wayland: use xcb unless the user chose otherwise.
  if (std::getenv("QT_QPA_PLATFORM") == nullptr) qputenv("QT_QPA_PLATFORM", "xcb");
  // A window's update request waits 5 ms by default before it paints; a new frame should not.
  if (std::getenv("QT_QPA_UPDATE_IDLE_TIME") == nullptr) qputenv("QT_QPA_UPDATE_IDLE_TIME", "0");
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

// The GL surface: the PLATFORM.md recipe (VTK's QVTKRenderWindowAdapter) on a QOpenGLWindow.
class VtkWindow : public QOpenGLWindow {
 public:
  VtkWindow() {
    m_window->SetMultiSamples(0);
    m_window->SetFrameBlitModeToNoBlit();
    m_window->AddRenderer(m_figure.renderer());
    for (const unsigned long ev : {vtkCommand::WindowMakeCurrentEvent, vtkCommand::WindowIsCurrentEvent,
                                   vtkCommand::WindowFrameEvent})
      m_observers.push_back(m_window->AddObserver(ev, this, &VtkWindow::onWindowEvent));
    // Keys go to the main window (its shortcuts, Esc among them), never to this surface.
    setFlag(Qt::WindowDoesNotAcceptFocus);
  }
  ~VtkWindow() override {
    if (context() != nullptr) makeCurrent();
    for (const unsigned long id : m_observers) m_window->RemoveObserver(id);
    m_window->Finalize();
    m_window->SetReadyForRendering(false);
    if (context() != nullptr) doneCurrent();
  }
  VtkWindow(const VtkWindow&) = delete;
  VtkWindow& operator=(const VtkWindow&) = delete;

  void setStyle(const scenes::FigureStyle& style) {
    m_figure.setStyle(style);
    update();
  }
  void setHighlight(std::size_t index) {
    // Every frame re-asserts the selected probe (MainWindow::showSelectedProbe); repainting an unchanged
    // picture would cost a second frame per slider step and delay the next result behind it.
    if (m_figure.setHighlight(index)) update();
  }
  bool has3d() const { return m_figure.has3d(); }
  const scenes::FigureStyle& style() const { return m_figure.style(); }
  void setFigure(const scenes::Figure& figure) {
    m_figure.setFigure(figure);
    const qreal dpr = devicePixelRatio();
    m_figure.resize(static_cast<int>(width() * dpr), static_cast<int>(height() * dpr));
    update();
  }
  scenes::FigureView::Hit hitAt(const QPointF& pos) const {
    const qreal dpr = devicePixelRatio();
    const int px = static_cast<int>(pos.x() * dpr);
    const int py = static_cast<int>((height() - pos.y()) * dpr);  // VTK's origin is bottom-left
    return m_figure.hitTest(px, py);
  }
  QImage grab() {
    if (context() == nullptr) return {};
    makeCurrent();
    const int* size = m_window->GetSize();
    QOpenGLFramebufferObject fbo(size[0], size[1]);
    drawInto(fbo.handle());
    QImage img = fbo.toImage();  // top row first, as a raster image
    doneCurrent();
    return img;
  }

  std::function<void(const QPointF&)> onMove, onPress;

 protected:
  void initializeGL() override {
    m_window->SetReadyForRendering(true);
    m_window->SetOwnContext(false);
    m_window->OpenGLInitContext();
  }
  void resizeGL(int w, int h) override {
    const qreal dpr = devicePixelRatio();
    const int pw = static_cast<int>(w * dpr), ph = static_cast<int>(h * dpr);
    m_window->SetSize(pw, ph);
    // The figure scales its fonts and margins with the device-pixel size itself (as `sphx render` does
    // at that size), so VTK's DPI stays at 72: raising it too would scale the text twice.
    m_figure.resize(pw, ph);
  }
  void paintGL() override { drawInto(defaultFramebufferObject()); }
  // A 3-D figure turns under a left-button drag and zooms with the wheel (as VTK's trackball camera);
  // 2-D figures only hear where the mouse is.
  void mouseMoveEvent(QMouseEvent* e) override {
    if (m_figure.has3d() && (e->buttons() & Qt::LeftButton) != 0) {
      const qreal dpr = devicePixelRatio();
      const QPointF d = (e->position() - m_last) * dpr;
      m_last = e->position();
      m_figure.orbit(d.x(), -d.y());  // VTK's y grows upward
      update();
      return;
    }
    if (onMove) onMove(e->position());
  }
  void mousePressEvent(QMouseEvent* e) override {
    m_last = e->position();
    if (onPress) onPress(e->position());
  }
  void wheelEvent(QWheelEvent* e) override {
    if (!m_figure.has3d()) return;
    const double steps = e->angleDelta().y() / 120.0;
    if (steps == 0.0) return;
    m_figure.zoom(std::pow(1.1, steps));
    update();
  }

 private:
  // Renders the figure and copies VTK's frame into the draw framebuffer `target`.
  void drawInto(GLuint target) {
    vtkOpenGLState* state = m_window->GetState();
    state->Reset();
    state->Push();
    m_window->Render();
    QOpenGLExtraFunctions* f = context()->extraFunctions();
    const int* size = m_window->GetSize();
    f->glBindFramebuffer(GL_DRAW_FRAMEBUFFER, target);
    const GLenum bufs[1] = {target == 0 ? static_cast<GLenum>(GL_BACK) : static_cast<GLenum>(GL_COLOR_ATTACHMENT0)};
    f->glDrawBuffers(1, bufs);
    m_window->BlitDisplayFramebuffer(0, 0, 0, size[0], size[1], 0, 0, size[0], size[1], GL_COLOR_BUFFER_BIT,
                                     GL_NEAREST);
    // Force alpha to 1 so the frame never blends with what lies behind it.
    f->glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_TRUE);
    f->glClearColor(0.0F, 0.0F, 0.0F, 1.0F);
    f->glClear(GL_COLOR_BUFFER_BIT);
    f->glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    state->Pop();
  }
  void onWindowEvent(vtkObject*, unsigned long event, void* callData) {
    switch (event) {
      case vtkCommand::WindowMakeCurrentEvent:
        // Not QOpenGLWindow::makeCurrent(): that re-binds Qt's framebuffer behind VTK's state cache.
        if (context() != nullptr) context()->makeCurrent(this);
        break;
      case vtkCommand::WindowIsCurrentEvent:
        *static_cast<bool*>(callData) = context() != nullptr && QOpenGLContext::currentContext() == context();
        break;
      case vtkCommand::WindowFrameEvent:
        break;  // drawInto blits the frame itself
      default:
        break;
    }
  }

  vtkNew<vtkGenericOpenGLRenderWindow> m_window;
  scenes::FigureView m_figure;
  std::vector<unsigned long> m_observers;
  QPointF m_last;  // the mouse at the last press or drag step
};

VtkView::VtkView(QWidget* parent) : QWidget(parent), m_window(new VtkWindow) {
  QWidget* container = QWidget::createWindowContainer(m_window, this);
  container->setFocusPolicy(Qt::NoFocus);
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addWidget(container);
  setMinimumSize(320, 240);
  connect(m_window, &QOpenGLWindow::frameSwapped, this, &VtkView::framePainted);
  // The panel and data coordinates under the mouse, if it is over a panel.
  m_window->onMove = [this](const QPointF& p) {
    if (const auto hit = m_window->hitAt(p); hit.panel >= 0) emit hovered(hit.panel, hit.x, hit.y);
  };
  m_window->onPress = [this](const QPointF& p) {
    if (const auto hit = m_window->hitAt(p); hit.panel >= 0) emit clicked(hit.panel, hit.x, hit.y);
  };
}

VtkView::~VtkView() = default;

void VtkView::setFigure(const scenes::Figure& figure) { m_window->setFigure(figure); }

void VtkView::setStyle(const scenes::FigureStyle& style) { m_window->setStyle(style); }

void VtkView::setHighlight(std::size_t index) { m_window->setHighlight(index); }

bool VtkView::has3d() const { return m_window->has3d(); }

const scenes::FigureStyle& VtkView::style() const { return m_window->style(); }

void VtkView::redraw() { m_window->update(); }

QImage VtkView::grabFramebuffer() { return m_window->grab(); }

QImage VtkView::presentedFrame() const {
  QScreen* screen = m_window->screen();
  return screen == nullptr ? QImage() : screen->grabWindow(m_window->winId()).toImage();
}

QWindow* VtkView::surface() const { return m_window; }

}  // namespace sphx::gui
