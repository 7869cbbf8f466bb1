#include "main_window.hpp"

#include <QAction>
#include <QPainter>
#include <QApplication>
#include <QCloseEvent>
#include <QComboBox>
#include <QFileDialog>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QMenuBar>
#include <QMessageBox>
#include <QProgressBar>
#include <QPushButton>
#include <QSaveFile>
#include <QSettings>
#include <QSignalBlocker>
#include <QSplitter>
#include <QStatusBar>
#include <QStyleFactory>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "param_panel.hpp"
#include "probe_panel.hpp"
#include "render.hpp"
#include "table_csv.hpp"
#include "vtk_view.hpp"

namespace sphx::gui {

namespace {

bool writeAtomically(const QString& path, const QByteArray& bytes, QString* error) {
  QSaveFile f(path);  // written to a temporary file and renamed on commit
  if (!f.open(QIODevice::WriteOnly) || f.write(bytes) != bytes.size() || !f.commit()) {
    *error = QObject::tr("cannot write %1: %2").arg(path, f.errorString());
    return false;
  }
  return true;
}

QPalette darkPalette() {
  QPalette p;
  const QColor window(45, 45, 48), base(30, 30, 32), text(230, 230, 230), highlight(86, 180, 233);
  p.setColor(QPalette::Window, window);
  p.setColor(QPalette::WindowText, text);
  p.setColor(QPalette::Base, base);
  p.setColor(QPalette::AlternateBase, window);
  p.setColor(QPalette::ToolTipBase, window);
  p.setColor(QPalette::ToolTipText, text);
  p.setColor(QPalette::Text, text);
  p.setColor(QPalette::Button, window);
  p.setColor(QPalette::ButtonText, text);
  p.setColor(QPalette::Highlight, highlight);
  p.setColor(QPalette::HighlightedText, Qt::black);
  p.setColor(QPalette::Disabled, QPalette::Text, QColor(130, 130, 130));
  p.setColor(QPalette::Disabled, QPalette::ButtonText, QColor(130, 130, 130));
  return p;
}

}  // namespace

MainWindow::MainWindow(const scenes::Preset& start, std::uint64_t memoryLimit, QWidget* parent)
    : QMainWindow(parent),
      m_computer(new Computer(this)),
      m_params(new ParamPanel),
      m_view(new VtkView),
      m_probe(new ProbePanel),
      m_scene(new QComboBox),
      m_message(new QLabel),
      m_status(new QLabel),
      m_caption(new QLabel),
      m_progress(new QProgressBar),
      m_cancel(new QPushButton(tr("Cancel"))) {
  m_computer->setMemoryLimit(memoryLimit);
  setWindowTitle(tr("sphx — SPH pressure-force explorer"));
  for (const std::string& name : scenes::presetNames()) {
    const scenes::Preset p = scenes::loadPreset(name);
    m_scene->addItem(QString::fromStdString(p.title.empty() ? name : p.title), QString::fromStdString("preset:" + name));
  }
  m_scene->insertSeparator(m_scene->count());
  for (const std::string& name : scenes::sceneNames())
    m_scene->addItem(tr("Scene: %1").arg(QString::fromStdString(name)), QString::fromStdString("scene:" + name));
  m_scene->setToolTip(tr("A paper figure (its preset parameters) or any scene with the current parameters"));

  auto* left = new QWidget;
  m_left = left;
  auto* leftCol = new QVBoxLayout(left);
  auto* sceneBox = new QGroupBox(tr("Figure"));
  (new QVBoxLayout(sceneBox))->addWidget(m_scene);
  auto* paramBox = new QGroupBox(tr("Parameters"));
  (new QVBoxLayout(paramBox))->addWidget(m_params);
  leftCol->addWidget(sceneBox);
  leftCol->addWidget(paramBox);
  auto* work = new QHBoxLayout;
  work->addWidget(m_progress, 1);
  work->addWidget(m_cancel);
  leftCol->addLayout(work);
  leftCol->addStretch(1);
  left->setMinimumWidth(280);
  left->setMaximumWidth(340);
  m_probe->setMaximumWidth(340);
  m_progress->setTextVisible(false);
  m_progress->setRange(0, 1);
  QSizePolicy keep = m_progress->sizePolicy();
  keep.setRetainSizeWhenHidden(true);  // the Cancel button does not jump when the bar hides
  m_progress->setSizePolicy(keep);
  m_cancel->setEnabled(false);
  m_cancel->setToolTip(tr("Stop the running computation (Esc)"));
  // Esc works from the first moment of a computation, before the button shows it is running.
  auto* escape = new QAction(this);
  escape->setShortcut(QKeySequence(Qt::Key_Escape));
  escape->setShortcutContext(Qt::WindowShortcut);
  connect(escape, &QAction::triggered, this, [this] { m_computer->cancel(); });
  addAction(escape);
  // The progress bar and the Cancel button appear only for work that lasts: every widget change
  // recomposes the whole window (with its GL view, in software on most test machines), which for a
  // slider move of a few tens of milliseconds would cost as much as the move itself.
  m_busyDelay.setSingleShot(true);
  m_busyDelay.setInterval(250);
  connect(&m_busyDelay, &QTimer::timeout, this, [this] {
    if (!m_computer->busy()) return;
    m_cancel->setEnabled(true);
    m_progress->setRange(0, std::max(m_progressTotal, 1));
    m_progress->setValue(m_progressDone);
    m_progress->show();
  });

  auto* centre = new QWidget;
  auto* centreCol = new QVBoxLayout(centre);
  centreCol->setContentsMargins(0, 0, 0, 0);
  m_message->setWordWrap(true);
  m_message->setStyleSheet("QLabel { background: #fbe3d6; color: #7a2b00; padding: 6px; border-radius: 3px; }");
  m_message->hide();
  centreCol->addWidget(m_message);
  centreCol->addWidget(m_view, 1);
  m_caption->setWordWrap(true);
  m_caption->setTextFormat(Qt::PlainText);
  m_caption->setContentsMargins(12, 6, 12, 10);
  m_caption->hide();
  centreCol->addWidget(m_caption);

  auto* split = new QSplitter;
  m_split = split;
  split->addWidget(left);
  split->addWidget(centre);
  split->addWidget(m_probe);
  split->setStretchFactor(1, 1);
  split->setSizes({300, 760, 300});
  split->setCollapsible(1, false);
  setCentralWidget(split);
  statusBar()->addWidget(m_status, 1);
  buildMenus();

  connect(m_params, &ParamPanel::parametersChanged, this, &MainWindow::onParamsChanged);
  connect(m_scene, &QComboBox::activated, this, &MainWindow::onSceneChosen);
  connect(m_cancel, &QPushButton::clicked, m_computer, &Computer::cancel);
  connect(m_computer, &Computer::started, this, [this] {
    // A determinate bar: a busy animation would repaint the window (and composite the GL view in
    // software) all through the computation, taking CPU from it.
    m_progressDone = 0;
    m_progressTotal = 1;
    if (m_progress->isVisible()) {
      m_progress->setRange(0, 1);
      m_progress->setValue(0);
    } else if (!m_busyDelay.isActive()) {
      m_busyDelay.start();
    }
  });
  connect(m_computer, &Computer::progressChanged, this, [this](int done, int total) {
    m_progressDone = done;
    m_progressTotal = total;
    if (!m_progress->isVisible()) return;
    m_progress->setRange(0, std::max(total, 1));
    m_progress->setValue(done);
  });
  connect(m_computer, &Computer::estimated, this, [this](quint64 serial, const QString& text) {
    if (serial == m_computer->latestSerial()) m_status->setText(tr("Computing %1").arg(text));
  });
  connect(m_computer, &Computer::resultReady, this, &MainWindow::onResult);
  connect(m_computer, &Computer::failed, this, [this](quint64, const QString& msg) {
    showMessage(tr("Not computed: %1").arg(msg));
  });
  connect(m_computer, &Computer::cancelled, this, [this] {
    if (!m_computer->busy()) {
      endBusy();
      m_status->setText(tr("Cancelled. ") + statusText());
    }
  });
  connect(m_view, &VtkView::hovered, this, &MainWindow::onHover);
  connect(m_view, &VtkView::clicked, this, [this](int panel, double x, double) {
    if (!m_shown) return;
    const std::size_t q = scenes::nearestProbe(m_shown->rendered, panel, x, 0.5);
    if (q != scenes::kNoProbe) selectProbe(q);
  });
  connect(m_view, &VtkView::framePainted, this, [this] {
    if (m_paintPending != 0) {
      const quint64 s = m_paintPending;
      m_paintPending = 0;
      showSelectedProbe();
      emit viewUpdated(s);
    }
  });

  QSettings settings;
  if (!restoreGeometry(settings.value("window/geometry").toByteArray())) resize(1360, 740);
  if (settings.value("view/dark", false).toBool() || QApplication::palette().color(QPalette::Window).lightness() < 100)
    setDark(true, false);
  loadPreset(start);
}

MainWindow::~MainWindow() = default;

void MainWindow::buildMenus() {
  QMenu* file = menuBar()->addMenu(tr("&File"));
  QAction* open = file->addAction(tr("&Open session…"), this, [this] {
    const QString p = QFileDialog::getOpenFileName(this, tr("Open session"), QString(), tr("Sessions (*.json)"));
    if (!p.isEmpty()) openSession(p);
  });
  open->setShortcut(QKeySequence::Open);
  QAction* save = file->addAction(tr("&Save session…"), this, [this] {
    const QString p = QFileDialog::getSaveFileName(this, tr("Save session"), "session.json", tr("Sessions (*.json)"));
    if (!p.isEmpty()) saveSession(p);
  });
  save->setShortcut(QKeySequence::Save);
  file->addSeparator();
  QAction* png = file->addAction(tr("Export &PNG…"), this, [this] {
    const QString p = QFileDialog::getSaveFileName(this, tr("Export PNG"), "sphx.png", tr("PNG images (*.png)"));
    if (!p.isEmpty()) exportPng(p);
  });
  png->setShortcut(QKeySequence(tr("Ctrl+E")));
  QAction* csv = file->addAction(tr("Export &CSV…"), this, [this] {
    const QString p = QFileDialog::getSaveFileName(this, tr("Export CSV"), "sphx.csv", tr("CSV files (*.csv)"));
    if (!p.isEmpty()) exportCsv(p);
  });
  csv->setShortcut(QKeySequence(tr("Ctrl+Shift+E")));
  QAction* viewStyle = file->addAction(tr("Export in the &view's style"));
  viewStyle->setCheckable(true);
  viewStyle->setToolTip(tr("Export PNG as the view shows it (dark, larger fonts); off: the publication style"));
  connect(viewStyle, &QAction::toggled, this, [this](bool on) { m_exportInViewStyle = on; });
  file->addSeparator();
  QAction* quit = file->addAction(tr("&Quit"), this, &QWidget::close);
  quit->setShortcut(QKeySequence::Quit);

  QMenu* view = menuBar()->addMenu(tr("&View"));
  QAction* reset = view->addAction(tr("&Reset to preset"), this, [this] { loadPreset(m_loaded); });
  reset->setShortcut(QKeySequence(tr("Ctrl+R")));
  m_darkAction = view->addAction(tr("&Dark mode"));
  m_darkAction->setCheckable(true);
  m_darkAction->setChecked(m_dark);
  connect(m_darkAction, &QAction::toggled, this, [this](bool on) { setDark(on); });
  m_presentAction = view->addAction(tr("&Presentation mode"));
  m_presentAction->setCheckable(true);
  m_presentAction->setShortcut(QKeySequence(Qt::Key_F11));
  m_presentAction->setToolTip(tr("Full screen, larger fonts in every panel and figure, and the paper's caption"));
  connect(m_presentAction, &QAction::toggled, this, [this](bool on) { setPresentationMode(on); });

  QMenu* help = menuBar()->addMenu(tr("&Help"));
  help->addAction(tr("&About sphx"), this, [this] {
    QMessageBox::about(this, tr("About sphx"),
                       tr("<b>sphx</b> studies how well SPH approximates the pressure force ∇P/ρ on a Plummer "
                          "sphere, after Capuzzo-Dolcetta &amp; Di Lisio, <i>Force Error Optimization in Smooth "
                          "Particle Hydrodynamics</i>."));
  });
}

void MainWindow::setDarkMode(bool on, bool remember) {
  if (remember) QSettings().setValue("view/dark", on);
  QApplication::setPalette(on ? darkPalette() : QApplication::style()->standardPalette());
}

void MainWindow::setDark(bool on, bool remember) {
  m_dark = on;
  setDarkMode(on, remember);
  if (m_darkAction != nullptr) {
    const QSignalBlocker b(m_darkAction);
    m_darkAction->setChecked(on);
  }
  applyFigureStyle();
}

void MainWindow::setPresentationMode(bool on) {
  if (on == m_presenting) return;
  m_presenting = on;
  if (on) {
    m_normalFont = QApplication::font();
    QFont big = m_normalFont;
    big.setPointSizeF(big.pointSizeF() * 1.4);
    QApplication::setFont(big);
    m_left->setFont(m_normalFont);  // the controls are the presenter's, the rest is for the room
    showFullScreen();
  } else {
    QApplication::setFont(m_normalFont);
    m_left->setFont(QFont());
    showNormal();
  }
  if (m_presentAction != nullptr) {
    const QSignalBlocker b(m_presentAction);
    m_presentAction->setChecked(on);
  }
  m_probe->setMaximumWidth(on ? 440 : 340);
  m_left->setMaximumWidth(on ? 460 : 340);
  // The figure keeps most of the screen: the side columns grow only on a wide one (a projector).
  const int side = on ? std::clamp(width() / 5, 300, 440) : 300;
  m_split->setSizes({side, std::max(width() - 2 * side, 400), side});
  applyFigureStyle();
  updateCaption();
}

void MainWindow::applyFigureStyle() {
  m_view->setStyle(scenes::FigureStyle{m_dark, m_presenting ? 1.3 : 1.0});
  m_probe->setDark(m_dark);
}

void MainWindow::updateCaption() {
  const std::string& c = m_current.caption;
  m_caption->setText(QString::fromStdString(c));
  QFont f = m_caption->font();
  f.setPointSizeF(QApplication::font().pointSizeF() * 1.15);
  m_caption->setFont(f);
  m_caption->setVisible(m_presenting && !c.empty());
}

QString MainWindow::caption() const { return m_caption->isVisible() ? m_caption->text() : QString(); }

void MainWindow::loadPreset(const scenes::Preset& p) {
  m_current = p;
  m_loaded = p;
  m_params->setParams(p.params);
  int idx = m_scene->findData(QString::fromStdString(p.name.empty() ? "scene:" + p.scene : "preset:" + p.name));
  if (idx < 0) idx = m_scene->findData(QString::fromStdString("scene:" + p.scene));  // a file of the user's: its scene
  if (idx >= 0) {
    const QSignalBlocker block(m_scene);
    m_scene->setCurrentIndex(idx);
  }
  showMessage(QString());
  updateCaption();
  m_computer->request(m_current);
}

bool MainWindow::chooseScene(const QString& name) {
  const int index = m_scene->findData("scene:" + name);
  if (index < 0) return false;
  m_scene->setCurrentIndex(index);
  onSceneChosen(index);
  return true;
}

void MainWindow::onSceneChosen(int index) {
  const QString item = m_scene->itemData(index).toString();
  if (item.startsWith("preset:")) {
    try {
      loadPreset(scenes::loadPreset(item.mid(7).toStdString()));
    } catch (const std::exception& e) {
      showMessage(QString::fromStdString(e.what()));
    }
  } else if (item.startsWith("scene:")) {
    m_current.scene = item.mid(6).toStdString();
    m_current.name.clear();
    m_current.title.clear();
    m_current.caption.clear();
    updateCaption();
    m_loaded = m_current;
    m_computer->request(m_current);
  }
}

void MainWindow::onParamsChanged() {
  scenes::SceneParams p = m_params->params();
  try {
    scenes::validate(p);
  } catch (const std::invalid_argument& e) {
    showMessage(tr("Not applied: %1").arg(QString::fromStdString(e.what())));
    return;
  }
  showMessage(QString());
  if (p.rc != m_current.params.rc && !m_rcNoted) {
    m_rcNoted = true;  // said once per window
    statusBar()->showMessage(tr("r_c rescales the figure exactly: at a fixed N and seed every relative error (E_r, "
                                "E_mod, E_dir, cos Θ) and N_n is the same for any r_c; only h, r and |∇P/ρ| scale"),
                             10000);
  }
  m_current.params = p;
  m_computer->request(m_current);
}

void MainWindow::onResult(const Outcome& out) {
  m_shown = out;
  m_paintPending = out.serial;  // before setFigure, which may paint at once
  m_view->setFigure(out.rendered.figure);
  if (m_selected >= out.rendered.probes.size()) m_selected = out.rendered.probes.empty() ? scenes::kNoProbe : 0;
  // The probe's plot follows once the new frame is on screen: redrawn now, its chart would be painted
  // before the frame and delay it.
  if (!m_computer->busy()) endBusy();
  updateStatus();
}

QPixmap MainWindow::screenshot() {
  QPixmap pix = grab();
  const QImage frame = m_view->grabFramebuffer();
  if (!frame.isNull()) {
    QPainter painter(&pix);
    painter.drawImage(QRect(m_view->mapTo(this, QPoint(0, 0)), m_view->size()), frame);
  }
  return pix;
}

void MainWindow::showSelectedProbe() {
  if (!m_shown) return;
  const auto& probes = m_shown->rendered.probes;
  m_probe->showProbe(m_selected < probes.size() ? &probes[m_selected] : nullptr, m_shown->preset.params.n);
  // A panel of the figure that follows the probe (kernel-comparison's (c)): the same charts, new data.
  if (scenes::linkProbe(m_shown->rendered, m_selected)) m_view->setFigure(m_shown->rendered.figure);
  // The probe plot and the 3-D view show the same probe (its anchor's x is its arrow's index there).
  std::size_t arrow = static_cast<std::size_t>(-1);
  if (m_view->has3d())
    for (const scenes::Anchor& a : m_shown->rendered.anchors)
      if (a.probe == m_selected) arrow = static_cast<std::size_t>(std::llround(a.x));
  m_view->setHighlight(arrow);
}

void MainWindow::endBusy() {
  m_busyDelay.stop();
  m_cancel->setEnabled(false);
  m_progress->hide();  // shown only while something lasting runs
}

void MainWindow::onHover(int panel, double x, double) {
  if (!m_shown) return;
  const std::size_t q = scenes::nearestProbe(m_shown->rendered, panel, x, 0.5);
  if (q != scenes::kNoProbe && q != m_selected) selectProbe(q);
}

void MainWindow::selectProbe(std::size_t index) {
  if (!m_shown || index >= m_shown->rendered.probes.size()) return;
  m_selected = index;
  showSelectedProbe();
}

void MainWindow::showMessage(const QString& text) {
  m_message->setText(text);
  m_message->setVisible(!text.isEmpty());
}

QString MainWindow::statusBarText() const { return m_status->text(); }

QString MainWindow::message() const { return m_message->isVisible() ? m_message->text() : QString(); }

QString MainWindow::statusText() const {
  if (!m_shown) return tr("Computing…");
  const auto& probes = m_shown->rendered.probes;
  QString s;
  if (!probes.empty()) {
    double hLo = INFINITY, hHi = -INFINITY;
    std::uint32_t nLo = UINT32_MAX, nHi = 0;
    for (const auto& p : probes) {
      if (std::isfinite(p.h)) {
        hLo = std::min(hLo, p.h);
        hHi = std::max(hHi, p.h);
      }
      nLo = std::min(nLo, p.nNgb);
      nHi = std::max(nHi, p.nNgb);
    }
    const double n = static_cast<double>(m_shown->preset.params.n);
    s = tr("h: %1 … %2   N_n: %3 … %4 (%5 … %6 % of N)   ")
            .arg(hLo, 0, 'g', 3)
            .arg(hHi, 0, 'g', 3)
            .arg(nLo)
            .arg(nHi)
            .arg(100.0 * nLo / n, 0, 'g', 3)
            .arg(100.0 * nHi / n, 0, 'g', 3);
  }
  const auto& c = m_shown->counts.stages;
  return s + tr("last computation %1 ms   (stages run so far: samples %2, densities %3, pressures %4, optima %5, "
                "double kernels %6, whole fields %7)")
                 .arg(1000.0 * m_shown->seconds, 0, 'f', 0)
                 .arg(c.particles)
                 .arg(c.densities)
                 .arg(c.pressure)
                 .arg(c.optima)
                 .arg(c.doubleKernel)
                 .arg(m_shown->counts.wholeFieldRuns);
}

void MainWindow::updateStatus() { m_status->setText(statusText()); }

bool MainWindow::openSession(const QString& path) {
  try {
    scenes::Preset p = scenes::loadPreset(path.toStdString());
    p.name.clear();  // a session is its own state, not a shipped preset
    loadPreset(p);
    return true;
  } catch (const std::exception& e) {
    showMessage(tr("Session not opened: %1").arg(QString::fromStdString(e.what())));
    return false;
  }
}

bool MainWindow::saveSession(const QString& path) {
  scenes::Preset p = m_current;
  p.name.clear();
  QString err;
  if (!writeAtomically(path, QByteArray::fromStdString(scenes::toJson(p)), &err)) {
    showMessage(err);
    return false;
  }
  return true;
}

bool MainWindow::exportPng(const QString& path, int w, int h) {
  if (!m_shown) return false;
  try {
    // The same renderer as `sphx render`: identical pixels for the same scene and size.
    const scenes::Image img =
        scenes::renderFigure(m_shown->rendered.figure, w, h, m_exportInViewStyle ? m_view->style() : scenes::FigureStyle{});
    const auto bytes = scenes::encodePng(img);
    QString err;
    if (!writeAtomically(path, QByteArray(reinterpret_cast<const char*>(bytes.data()), static_cast<qsizetype>(bytes.size())),
                         &err)) {
      showMessage(err);
      return false;
    }
    m_view->redraw();
    return true;
  } catch (const std::exception& e) {
    showMessage(tr("PNG not written: %1").arg(QString::fromStdString(e.what())));
    return false;
  }
}

bool MainWindow::exportCsv(const QString& path) {
  if (!m_shown) return false;
  std::ostringstream os;
  scenes::writeCsv(os, m_shown->rendered.table);
  QString err;
  if (!writeAtomically(path, QByteArray::fromStdString(os.str()), &err)) {
    showMessage(err);
    return false;
  }
  return true;
}

void MainWindow::closeEvent(QCloseEvent* e) {
  QSettings().setValue("window/geometry", saveGeometry());
  m_computer->cancel();
  QMainWindow::closeEvent(e);
}

}  // namespace sphx::gui
