#include "param_panel.hpp"

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QSignalBlocker>
#include <QSlider>
#include <QSpinBox>
#include <cmath>

namespace sphx::gui {

namespace {
constexpr int kSteps = 1000;
}

SliderSpin::SliderSpin(double lo, double hi, int decimals, bool logScale, QWidget* parent)
    : QWidget(parent), m_lo(lo), m_hi(hi), m_log(logScale), m_slider(new QSlider(Qt::Horizontal)), m_spin(new QDoubleSpinBox) {
  m_slider->setRange(0, kSteps);
  m_spin->setRange(lo, hi);
  m_spin->setDecimals(decimals);
  m_spin->setSingleStep(decimals == 0 ? 100.0 : std::pow(10.0, -decimals + 1) / 2.0);
  m_spin->setKeyboardTracking(false);
  auto* row = new QHBoxLayout(this);
  row->setContentsMargins(0, 0, 0, 0);
  row->addWidget(m_slider, 3);
  row->addWidget(m_spin, 2);
  connect(m_slider, &QSlider::valueChanged, this, [this](int s) {
    const double v = fromSlider(s);
    {
      const QSignalBlocker block(m_spin);
      m_spin->setValue(v);
    }
    emit valueChanged(m_spin->value());
  });
  connect(m_spin, &QDoubleSpinBox::valueChanged, this, [this](double v) {
    {
      const QSignalBlocker block(m_slider);
      m_slider->setValue(toSlider(v));
    }
    emit valueChanged(v);
  });
}

int SliderSpin::toSlider(double v) const {
  const double f = m_log ? std::log(v / m_lo) / std::log(m_hi / m_lo) : (v - m_lo) / (m_hi - m_lo);
  return static_cast<int>(std::lround(std::clamp(f, 0.0, 1.0) * kSteps));
}

double SliderSpin::fromSlider(int s) const {
  const double f = static_cast<double>(s) / kSteps;
  return m_log ? m_lo * std::pow(m_hi / m_lo, f) : m_lo + f * (m_hi - m_lo);
}

double SliderSpin::value() const { return m_spin->value(); }

void SliderSpin::setValue(double v) {
  if (m_spin->value() == m_spin->valueFromText(m_spin->textFromValue(v))) return;
  m_spin->setValue(v);  // moves the slider and emits valueChanged
}

void SliderSpin::setToolTips(const QString& tip) {
  m_slider->setToolTip(tip);
  m_spin->setToolTip(tip);
}

namespace {
// The widget's value, unless it still shows `exact` rounded to its decimals: a preset's γ = 5/3 stays
// 5/3, not the 1.667 the spin box displays.
double shownOr(const SliderSpin* s, double exact) {
  const QDoubleSpinBox* spin = s->spin();
  return spin->value() == spin->valueFromText(spin->textFromValue(exact)) ? exact : spin->value();
}
}  // namespace

ParamPanel::ParamPanel(QWidget* parent)
    : QWidget(parent),
      m_rc(new SliderSpin(0.02, 5.0, 3, true)),
      m_gamma(new SliderSpin(0.1, 5.0, 3, false)),
      m_n(new SliderSpin(1000, 200000, 0, true)),
      m_ratio(new SliderSpin(0.25, 4.0, 3, true)),
      m_ratioLabel(new QLabel),
      m_seed(new QSpinBox),
      m_perShell(new QSpinBox),
      m_method(new QComboBox),
      m_kernel(new QComboBox),
      m_percent(new QDoubleSpinBox),
      m_eta(new QDoubleSpinBox),
      m_windowLo(new QDoubleSpinBox),
      m_windowHi(new QDoubleSpinBox),
      m_emodChoice(new QComboBox),
      m_colouring(new QComboBox) {
  auto* form = new QFormLayout(this);
  form->setFieldGrowthPolicy(QFormLayout::AllNonFixedFieldsGrow);
  m_rc->setToolTips(tr("Plummer radius r_c: ρ(r) = 3M/(4π r_c³) (1 + r²/r_c²)^(−5/2), eq. (12)"));
  m_gamma->setToolTips(tr("Polytropic exponent γ of the state law P = K ρ^γ (Sect. 2); the exact field is "
                          "∇P/ρ = Kγ ρ^(γ−2) ∇ρ"));
  m_n->setToolTips(tr("Number of particles N sampling the Plummer sphere, eq. (13); each has mass M/N"));
  m_ratio->setToolTips(tr("h/h_opt. E_r-optimal h: eq. (3) at h/h_opt times each probe's own optimum. Fixed "
                          "count and η rule: at h/h_opt times their h. Double kernel: k = h_dir / h_mod (the "
                          "paper's h/h_opt, Sect. 3.1): the direction of ∇P/ρ comes from h_dir = k·h_mod, its "
                          "modulus from h_mod; the paper uses 2 and ∛2"));
  m_seed->setRange(0, 1000000);
  m_seed->setToolTip(tr("Seed of the sampler (SplitMix64); one seed gives the same particles everywhere"));
  m_method->addItem(tr("E_r-optimal h"), static_cast<int>(scenes::Method::ErOptimal));
  // Names short enough for the panel; the long form is the item's tooltip.
  m_method->addItem(tr("double kernel"), static_cast<int>(scenes::Method::DoubleKernel));
  m_method->setItemData(m_method->count() - 1, tr("double kernel with the E_mod-optimal h_mod"), Qt::ToolTipRole);
  m_method->addItem(tr("fixed count"), static_cast<int>(scenes::Method::FixedCount));
  m_method->setItemData(m_method->count() - 1, tr("fixed neighbour count N_n"), Qt::ToolTipRole);
  m_method->addItem(tr("η rule"), static_cast<int>(scenes::Method::EtaRule));
  m_method->setToolTip(tr("How the SPH vector is obtained: h minimising E_r = |e − a|/|e| (eq. 9); the double "
                          "kernel with h_mod minimising E_mod (eq. 11) and h_dir = k·h_mod; h_mod giving a "
                          "fixed N_n (usual SPH when k = 1); or h_mod from the η rule of GADGET, SWIFT and "
                          "Phantom, h = η (m/ρ)^(1/3) with ρ at that h"));
  // The name alone fits the panel (the label would be cut); the footnote's words are each item's tooltip.
  for (const KernelKind k : kKernelKinds) {
    m_kernel->addItem(QString::fromStdString(kernelName(k)), QString::fromStdString(kernelName(k)));
    m_kernel->setItemData(m_kernel->count() - 1, QString::fromStdString(scenes::kernelLabel(k)), Qt::ToolTipRole);
  }
  m_kernel->setToolTip(tr("The smoothing kernel W(r, h) of eqs. (3) and (4): the paper's cubic spline M4 (eq. 2, "
                          "support 2h), the quartic and quintic B-splines M5 (2.5h) and M6 (3h), or the Wendland "
                          "C2, C4 and C6 kernels (2h). N_n counts the neighbours inside the support. A new kernel "
                          "recomputes the densities and what follows, never the sample"));
  m_eta->setRange(0.7, 4.0);
  m_eta->setDecimals(2);
  m_eta->setSingleStep(0.05);
  m_eta->setToolTip(tr("η of the η rule: h_i = η (m_i/ρ_i)^(1/3), solved per particle; N_n ≈ (4π/3)(ζη)³ for the "
                       "kernel's support ζh (58 for M4 at η = 1.2); η must exceed the kernel's (σ f(0))^(1/3), 0.683 for M4"));
  m_percent->setRange(0.1, 90.0);
  m_percent->setDecimals(1);
  m_percent->setSuffix(" %");
  m_percent->setToolTip(tr("N_n as a percentage of N for the fixed-count method: N_n counts the other particles "
                           "within the kernel's support (2h for the cubic spline, eq. (2))"));
  for (QDoubleSpinBox* w : {m_windowLo, m_windowHi}) {
    w->setDecimals(1);
    w->setToolTip(tr("The optima are taken over the h whose N_n lies in this window (% of N); the global optimum "
                     "over every h > 0 is still shown for the probe, and a figure marks with × a probe whose "
                     "global optimum lies outside"));
  }
  m_windowLo->setRange(0.0, 99.9);
  m_windowHi->setRange(0.1, 100.0);
  auto* window = new QWidget;
  auto* windowRow = new QHBoxLayout(window);
  windowRow->setContentsMargins(0, 0, 0, 0);
  windowRow->addWidget(m_windowLo);
  windowRow->addWidget(m_windowHi);
  for (const ModulusChoice c : kModulusChoices)
    m_emodChoice->addItem(QString::fromStdString(modulusChoiceName(c)), static_cast<int>(c));
  m_emodChoice->setToolTip(tr("E_mod = 0 at every crossing |a| = |e|: h_opt(E_mod) is the one nearest the E_r "
                              "optimum (nearest-er), the one with the lowest E_r (lowest-er) or the first "
                              "(smallest-h)"));
  m_colouring->addItem(tr("r/r_c"), "r");
  m_colouring->addItem(tr("grey"), "grey");
  m_colouring->addItem(tr("density error |ρ/ρ_exact − 1|"), "density-error");
  m_colouring->addItem(tr("E_r"), "er");
  m_colouring->setToolTip(tr("The 3-D view's points (scene particles-3d): by r/r_c, plain, or by the density error "
                             "or E_r of every particle at the fixed-count h (these two compute the whole field once)"));
  m_perShell->setRange(1, 300);
  m_perShell->setToolTip(tr("Probes per shell: the particles nearest to r/r_c = 0, 1 and 2 (the paper: 30)"));
  form->addRow(tr("r_c"), m_rc);
  form->addRow(tr("γ"), m_gamma);
  form->addRow(tr("N"), m_n);
  form->addRow(m_ratioLabel, m_ratio);
  form->addRow(tr("Seed"), m_seed);
  form->addRow(tr("Method"), m_method);
  form->addRow(tr("Kernel"), m_kernel);
  form->addRow(tr("N_n (fixed count)"), m_percent);
  form->addRow(tr("η (η rule)"), m_eta);
  form->addRow(tr("N_n window (%)"), window);
  form->addRow(tr("h_opt(E_mod)"), m_emodChoice);
  form->addRow(tr("Probes per shell"), m_perShell);
  form->addRow(tr("3-D colouring"), m_colouring);
  for (SliderSpin* s : {m_rc, m_gamma, m_n, m_ratio})
    connect(s, &SliderSpin::valueChanged, this, &ParamPanel::parametersChanged);
  connect(m_seed, &QSpinBox::valueChanged, this, &ParamPanel::parametersChanged);
  connect(m_perShell, &QSpinBox::valueChanged, this, &ParamPanel::parametersChanged);
  connect(m_percent, &QDoubleSpinBox::valueChanged, this, &ParamPanel::parametersChanged);
  connect(m_eta, &QDoubleSpinBox::valueChanged, this, &ParamPanel::parametersChanged);
  // LO < HI always: each end bounds the other.
  connect(m_windowLo, &QDoubleSpinBox::valueChanged, this, [this](double v) {
    m_windowHi->setMinimum(v + 0.1);
    emit parametersChanged();
  });
  connect(m_windowHi, &QDoubleSpinBox::valueChanged, this, [this](double v) {
    m_windowLo->setMaximum(v - 0.1);
    emit parametersChanged();
  });
  connect(m_emodChoice, &QComboBox::currentIndexChanged, this, &ParamPanel::parametersChanged);
  connect(m_colouring, &QComboBox::currentIndexChanged, this, &ParamPanel::parametersChanged);
  connect(m_kernel, &QComboBox::currentIndexChanged, this, &ParamPanel::parametersChanged);
  connect(m_method, &QComboBox::currentIndexChanged, this, [this] {
    m_percent->setEnabled(m_method->currentData().toInt() == static_cast<int>(scenes::Method::FixedCount));
    m_eta->setEnabled(m_method->currentData().toInt() == static_cast<int>(scenes::Method::EtaRule));
    // The slider's value stays with the method it was set for; it shows the new method's own.
    scenes::SceneParams shown = m_base;
    shown.method = m_shownMethod;
    scenes::setHOverHopt(shown, shownOr(m_ratio, scenes::hOverHopt(shown)));
    m_base.ratio = shown.ratio;
    m_base.hRatio = shown.hRatio;
    showMethod(static_cast<scenes::Method>(m_method->currentData().toInt()));
    emit parametersChanged();
  });
  setParams(m_base);
}

void ParamPanel::setParams(const scenes::SceneParams& p) {
  m_base = p;
  const QSignalBlocker b0(this);
  m_rc->setValue(p.rc);
  m_gamma->setValue(p.gamma);
  m_n->setValue(static_cast<double>(p.n));
  showMethod(p.method);
  m_seed->setValue(static_cast<int>(p.seed));
  m_perShell->setValue(static_cast<int>(p.perShell));
  m_percent->setValue(p.neighbourPercent);
  m_method->setCurrentIndex(m_method->findData(static_cast<int>(p.method)));
  m_percent->setEnabled(p.method == scenes::Method::FixedCount);
  m_eta->setValue(p.eta);
  m_eta->setEnabled(p.method == scenes::Method::EtaRule);
  const QSignalBlocker b1(m_windowLo), b2(m_windowHi), b3(m_emodChoice), b4(m_colouring), b5(m_kernel);
  m_kernel->setCurrentIndex(std::max(0, m_kernel->findData(QString::fromStdString(kernelName(p.kernel)))));
  m_colouring->setCurrentIndex(std::max(0, m_colouring->findData(QString::fromStdString(p.colouring))));
  m_windowLo->setRange(0.0, p.window.hi - 0.1);
  m_windowHi->setRange(p.window.lo + 0.1, 100.0);
  m_windowLo->setValue(p.window.lo);
  m_windowHi->setValue(p.window.hi);
  m_emodChoice->setCurrentIndex(m_emodChoice->findData(static_cast<int>(p.emodChoice)));
}


void ParamPanel::showMethod(scenes::Method m) {
  m_shownMethod = m;
  scenes::SceneParams p = m_base;
  p.method = m;
  const QSignalBlocker b(m_ratio);
  m_ratio->setValue(scenes::hOverHopt(p));
  m_ratioLabel->setText(QString::fromStdString(scenes::hOverHoptLabel(m)));
}

scenes::SceneParams ParamPanel::params() const {
  scenes::SceneParams p = m_base;
  p.rc = shownOr(m_rc, m_base.rc);
  p.gamma = shownOr(m_gamma, m_base.gamma);
  p.n = static_cast<std::size_t>(std::llround(m_n->value()));
  p.method = static_cast<scenes::Method>(m_method->currentData().toInt());
  scenes::setHOverHopt(p, shownOr(m_ratio, scenes::hOverHopt(p)));
  p.seed = static_cast<std::uint64_t>(m_seed->value());
  p.perShell = static_cast<std::size_t>(m_perShell->value());
  p.neighbourPercent = m_percent->value();
  p.eta = m_eta->value() == m_eta->valueFromText(m_eta->textFromValue(m_base.eta)) ? m_base.eta : m_eta->value();
  p.method = static_cast<scenes::Method>(m_method->currentData().toInt());
  p.window = NeighbourWindow{m_windowLo->value(), m_windowHi->value()};
  p.emodChoice = static_cast<ModulusChoice>(m_emodChoice->currentData().toInt());
  p.colouring = m_colouring->currentData().toString().toStdString();
  p.kernel = parseKernel(m_kernel->currentData().toString().toStdString());
  return p;
}

}  // namespace sphx::gui
