#pragma once
// The linked plot beside the main view: E_r, E_mod and E_dir against h for the probe under the mouse
// (or the selected one), with its numbers: r/r_c, h, N_n, E_r, E_mod, E_dir.
#include <QWidget>

#include "scene.hpp"

class QChart;
class QChartView;
class QLabel;
class QLineSeries;
class QLogValueAxis;

namespace sphx::gui {

class ProbePanel : public QWidget {
  Q_OBJECT
 public:
  explicit ProbePanel(QWidget* parent = nullptr);
  void showProbe(const scenes::ProbeInfo* probe, std::size_t n);  // nullptr: nothing selected
  QString numbersText() const;
  // Light lines and text on a dark ground (the window's dark mode), or the default.
  void setDark(bool on);

 private:
  // The probe's optimum flags, and with a window its global E_r optimum over every h > 0.
  static QString globalText(const scenes::ProbeInfo& p, std::size_t n);
  QChart* m_chart;
  QChartView* m_view;
  QLineSeries *m_er, *m_emod, *m_edir, *m_mark;
  QLogValueAxis *m_x, *m_y;
  QLabel* m_numbers;
};

}  // namespace sphx::gui
