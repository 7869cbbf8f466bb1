#pragma once
#include <cstdint>
// The explorer's window: parameters on the left, the VTK scene in the middle, the linked E(h) plot and
// the probe's numbers on the right, the status bar below. It edits a Preset and shows what the
// Computer returns; it computes nothing itself.
#include <QMainWindow>
#include <QPixmap>
#include <QTimer>
#include <optional>

#include "computer.hpp"
#include "presets.hpp"

class QComboBox;
class QLabel;
class QProgressBar;
class QPushButton;
class QSplitter;

namespace sphx::gui {

class ParamPanel;
class ProbePanel;
class VtkView;

class MainWindow : public QMainWindow {
  Q_OBJECT
 public:
  // memoryLimit: refuse work estimated above this many bytes (0: the memory available).
  explicit MainWindow(const scenes::Preset& start, std::uint64_t memoryLimit = 0, QWidget* parent = nullptr);
  ~MainWindow() override;

  const scenes::Preset& current() const { return m_current; }
  const std::optional<Outcome>& shown() const { return m_shown; }
  ParamPanel* params() const { return m_params; }
  VtkView* view() const { return m_view; }
  // The whole window as shown, the VTK view's frame included (a plain grab() leaves the view's own
  // GL surface out).
  QPixmap screenshot();
  Computer* computer() const { return m_computer; }
  ProbePanel* probePanel() const { return m_probe; }
  QString message() const;     // the inline message, empty when none
  QString statusBarText() const;  // what the status bar shows now
  QString statusText() const;

  // Shows the scene `name` (an entry of the figure list, as if chosen there) with the current
  // parameters; false if the list has no such scene.
  bool chooseScene(const QString& name);
  // Replaces the whole state by a preset or session file; on error keeps the state and shows why.
  bool openSession(const QString& path);
  bool saveSession(const QString& path);
  bool exportPng(const QString& path, int w = 1200, int h = 800);
  bool exportCsv(const QString& path);
  void selectProbe(std::size_t index);
  // The dark palette (or the platform's), remembered in QSettings unless `remember` is false.
  static void setDarkMode(bool on, bool remember = true);
  // The dark palette and dark VTK figures; Export PNG keeps the publication (light) style unless
  // setExportInViewStyle(true) (File menu) asks for the view's.
  void setDark(bool on, bool remember = true);
  void setExportInViewStyle(bool on) { m_exportInViewStyle = on; }
  // Presentation mode (View menu, F11): full screen, larger fonts in every panel and figure, and the
  // paper's caption of the current figure under it.
  void setPresentationMode(bool on);
  bool presentationMode() const { return m_presenting; }
  QString caption() const;  // the caption under the figure, empty when none is shown

 signals:
  // The first frame painted after the result of request `serial` was put on screen.
  void viewUpdated(quint64 serial);

 protected:
  void closeEvent(QCloseEvent* e) override;

 private:
  void buildMenus();
  void loadPreset(const scenes::Preset& p);
  void onParamsChanged();
  void onSceneChosen(int index);
  void onResult(const Outcome& out);
  void onHover(int panel, double x, double y);
  void endBusy();
  void showSelectedProbe();
  void showMessage(const QString& text);
  void updateStatus();

  scenes::Preset m_current;
  scenes::Preset m_loaded;  // what "Reset to preset" returns to
  std::optional<Outcome> m_shown;
  std::size_t m_selected = scenes::kNoProbe;
  quint64 m_paintPending = 0;
  Computer* m_computer;
  ParamPanel* m_params;
  VtkView* m_view;
  ProbePanel* m_probe;
  QComboBox* m_scene;
  QLabel* m_message;
  QLabel* m_status;
  QLabel* m_caption;
  QWidget* m_left = nullptr;  // the parameter column
  QSplitter* m_split = nullptr;
  bool m_dark = false, m_presenting = false, m_exportInViewStyle = false;
  QFont m_normalFont;  // the application font outside presentation mode
  QAction* m_presentAction = nullptr;
  QAction* m_darkAction = nullptr;
  void applyFigureStyle();
  void updateCaption();
  bool m_rcNoted = false;  // the status bar has said that relative errors do not depend on r_c
  QProgressBar* m_progress;
  QPushButton* m_cancel;
  QTimer m_busyDelay;
  int m_progressDone = 0, m_progressTotal = 1;
};

}  // namespace sphx::gui
