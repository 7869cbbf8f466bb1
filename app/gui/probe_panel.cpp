#include "probe_panel.hpp"

#include <QChart>
#include <QChartView>
#include <QLabel>
#include <QLineSeries>
#include <QLogValueAxis>
#include <QPen>
#include <QVBoxLayout>
#include <cmath>

namespace sphx::gui {

namespace {
QColor okabeIto(scenes::Colour c) {
  const auto v = scenes::rgb(c);
  return {v[0], v[1], v[2]};
}
void fill(QLineSeries* s, const std::vector<double>& x, const std::vector<double>& y) {
  QList<QPointF> pts;
  for (std::size_t i = 0; i < x.size() && i < y.size(); ++i)
    if (std::isfinite(x[i]) && std::isfinite(y[i]) && x[i] > 0 && y[i] > 0) pts.append({x[i], std::max(y[i], 1e-4)});
  s->replace(pts);
}
}  // namespace

ProbePanel::ProbePanel(QWidget* parent)
    : QWidget(parent),
      m_chart(new QChart),
      m_view(new QChartView(m_chart)),
      m_er(new QLineSeries),
      m_emod(new QLineSeries),
      m_edir(new QLineSeries),
      m_mark(new QLineSeries),
      m_x(new QLogValueAxis),
      m_y(new QLogValueAxis),
      m_numbers(new QLabel) {
  m_er->setName("E_r");
  m_emod->setName("E_mod");
  m_edir->setName("E_dir");
  m_mark->setName(tr("h used"));
  m_er->setPen(QPen(okabeIto(scenes::Colour::Black), 2));
  m_emod->setPen(QPen(okabeIto(scenes::Colour::Blue), 2, Qt::DashLine));
  m_edir->setPen(QPen(okabeIto(scenes::Colour::Vermillion), 2, Qt::DashDotLine));
  m_mark->setPen(QPen(okabeIto(scenes::Colour::Grey), 1, Qt::DotLine));
  for (QLineSeries* s : {m_er, m_emod, m_edir, m_mark}) m_chart->addSeries(s);
  m_x->setTitleText("h");
  m_x->setLabelFormat("%g");
  m_x->setBase(10);
  m_y->setTitleText(tr("error"));
  m_y->setLabelFormat("%g");
  m_y->setRange(1e-4, 3.0);
  m_chart->addAxis(m_x, Qt::AlignBottom);
  m_chart->addAxis(m_y, Qt::AlignLeft);
  for (QLineSeries* s : {m_er, m_emod, m_edir, m_mark}) {
    s->attachAxis(m_x);
    s->attachAxis(m_y);
  }
  m_chart->setTitle(tr("Errors against h"));
  m_chart->legend()->setAlignment(Qt::AlignBottom);
  QFont small = m_chart->legend()->font();
  small.setPointSizeF(small.pointSizeF() * 0.85);
  m_chart->legend()->setFont(small);
  m_chart->setMargins(QMargins(4, 4, 4, 4));
  m_view->setRenderHint(QPainter::Antialiasing);
  m_view->setMinimumSize(260, 240);
  m_numbers->setTextInteractionFlags(Qt::TextSelectableByMouse);
  m_numbers->setWordWrap(true);
  auto* col = new QVBoxLayout(this);
  col->setContentsMargins(0, 0, 0, 0);
  col->addWidget(m_view, 1);
  col->addWidget(m_numbers);
  showProbe(nullptr, 0);
}

void ProbePanel::showProbe(const scenes::ProbeInfo* p, std::size_t n) {
  if (p == nullptr) {
    for (QLineSeries* s : {m_er, m_emod, m_edir, m_mark}) s->clear();
    m_chart->setTitle(tr("Errors against h"));
    m_numbers->setText(tr("Hover over or click a vector (or a point) to see its probe."));
    return;
  }
  fill(m_er, p->hGrid, p->eR);
  fill(m_emod, p->hGrid, p->eMod);
  fill(m_edir, p->hGrid, p->eDir);
  double lo = 1.0;
  for (const auto* v : {&p->eR, &p->eMod, &p->eDir})
    for (const double e : *v)
      if (std::isfinite(e) && e > 0) lo = std::min(lo, e);
  lo = std::pow(10.0, std::floor(std::log10(std::max(lo, 1e-4))));
  m_y->setRange(lo, 3.0);
  m_mark->replace(QList<QPointF>{{p->h, lo}, {p->h, 3.0}});
  // A new range or title lays the chart out again and paints it a second time, after the first paint (each
  // γ step painted it twice, ~2.5 ms of the GUI thread while the next step computes): set only on a change.
  if (!p->hGrid.empty() && (m_x->min() != p->hGrid.front() || m_x->max() != p->hGrid.back()))
    m_x->setRange(p->hGrid.front(), p->hGrid.back());
  if (const QString title = tr("Probe %1: errors against h").arg(p->id); m_chart->title() != title) m_chart->setTitle(title);
  const double pct = n > 0 ? 100.0 * p->nNgb / static_cast<double>(n) : 0.0;
  m_numbers->setText(tr("<b>particle %1</b> %2<br>r/r_c = %3<br>h = %4 (h_opt: E_r %5, E_mod %6)<br>"
                        "N_n = %7 (%8 % of N)<br>E_r = %9 %, E_mod = %10 %, E_dir = %11")
                         .arg(p->id)
                         .arg(QString::fromStdString(p->shell))
                         .arg(p->rOverRc, 0, 'g', 4)
                         .arg(p->h, 0, 'g', 4)
                         .arg(p->hOptEr, 0, 'g', 4)
                         .arg(p->hOptEmod, 0, 'g', 4)
                         .arg(p->nNgb)
                         .arg(pct, 0, 'g', 3)
                         .arg(100.0 * p->errors.eR, 0, 'g', 3)
                         .arg(p->errors.eMod < scenes::kEmodRoundingFloor
                                  ? QString("&lt; %1").arg(100.0 * scenes::kEmodRoundingFloor, 0, 'g', 1)  // rich text: a bare "<" opens a tag and hides the rest
                                  : QString::number(100.0 * p->errors.eMod, 'g', 3))
                         .arg(p->errors.eDir, 0, 'g', 3) +
                     globalText(*p, n));
}

QString ProbePanel::globalText(const scenes::ProbeInfo& p, std::size_t n) {
  QString flags;
  if (p.optimumFlags != 0U) flags = tr("<br>flags: %1").arg(QString::fromStdString(optimumFlagNames(p.optimumFlags)));
  if (!p.windowed || !std::isfinite(p.global.h)) return flags;
  return tr("<br>global E_r optimum: h = %1, N_n = %2 (%3 % of N), E_r = %4 %%5")
             .arg(p.global.h, 0, 'g', 4)
             .arg(p.global.nNgb)
             .arg(n > 0 ? 100.0 * p.global.nNgb / static_cast<double>(n) : 0.0, 0, 'g', 3)
             .arg(100.0 * p.global.errors.eR, 0, 'g', 3)
             .arg((p.global.h == p.hOptEr) ? QString() : tr(" (outside the window)")) +
         flags;
}

QString ProbePanel::numbersText() const { return m_numbers->text(); }

void ProbePanel::setDark(bool on) {
  const QColor ground = on ? QColor(34, 34, 36) : QColor(Qt::white);
  const QColor ink = on ? QColor(225, 225, 225) : QColor(Qt::black);
  m_chart->setBackgroundBrush(ground);
  m_chart->setTitleBrush(ink);
  m_chart->legend()->setLabelColor(ink);
  for (QLogValueAxis* a : {m_x, m_y}) {
    a->setLabelsColor(ink);
    a->setTitleBrush(ink);
    a->setLinePenColor(ink);
    a->setGridLineColor(on ? QColor(70, 70, 74) : QColor(220, 220, 220));
  }
  m_er->setPen(QPen(on ? ink : okabeIto(scenes::Colour::Black), 2));  // the black curve turns light
}

}  // namespace sphx::gui
