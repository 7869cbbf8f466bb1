#pragma once
// The parameter panel: a slider with a spin box for r_c, γ, N and h/h_opt, and the seed, method,
// kernel, neighbour percentage and probe set. It only edits SceneParams; it computes nothing.
#include <QWidget>

#include "scene.hpp"

class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QSlider;
class QSpinBox;

namespace sphx::gui {

// A slider and a spin box showing one value; the slider can be logarithmic.
class SliderSpin : public QWidget {
  Q_OBJECT
 public:
  SliderSpin(double lo, double hi, int decimals, bool logScale, QWidget* parent = nullptr);
  double value() const;
  void setValue(double v);  // emits valueChanged only if the value changes
  QSlider* slider() const { return m_slider; }
  QDoubleSpinBox* spin() const { return m_spin; }
  void setToolTips(const QString& tip);

 signals:
  void valueChanged(double v);

 private:
  int toSlider(double v) const;
  double fromSlider(int s) const;
  double m_lo, m_hi;
  bool m_log;
  QSlider* m_slider;
  QDoubleSpinBox* m_spin;
};

class ParamPanel : public QWidget {
  Q_OBJECT
 public:
  explicit ParamPanel(QWidget* parent = nullptr);
  void setParams(const scenes::SceneParams& p);  // shows them without emitting
  scenes::SceneParams params() const;

  SliderSpin* rc() const { return m_rc; }
  SliderSpin* gamma() const { return m_gamma; }
  SliderSpin* n() const { return m_n; }
  SliderSpin* ratio() const { return m_ratio; }
  QDoubleSpinBox* windowLo() const { return m_windowLo; }
  QDoubleSpinBox* windowHi() const { return m_windowHi; }
  QComboBox* emodChoice() const { return m_emodChoice; }
  QComboBox* colouring() const { return m_colouring; }
  QComboBox* kernel() const { return m_kernel; }

 signals:
  void parametersChanged();

 private:
  scenes::SceneParams m_base;  // the values the panel has no control for (γ lists, grids, …)
  SliderSpin *m_rc, *m_gamma, *m_n, *m_ratio;  // m_ratio: h/h_opt (scenes::hOverHopt)
  QLabel* m_ratioLabel;
  scenes::Method m_shownMethod = scenes::Method::ErOptimal;  // the method the slider's value belongs to
  void showMethod(scenes::Method m);
  QSpinBox *m_seed, *m_perShell;
  QComboBox* m_method;
  QComboBox* m_kernel;  // the smoothing kernel (kernelName of each KernelKind as its data)
  QDoubleSpinBox* m_percent;
  QDoubleSpinBox* m_eta;
  QDoubleSpinBox *m_windowLo, *m_windowHi;  // the optima's window of N_n, % of N
  QComboBox* m_emodChoice;                  // which crossing |a| = |e| is h_opt(E_mod)
  QComboBox* m_colouring;                   // the 3-D view's point colours
};

}  // namespace sphx::gui
