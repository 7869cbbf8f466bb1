#include "vtk_figure.hpp"

#include "vtk_scene3d.hpp"

#include <stdexcept>

#include <vtkActor.h>
#include <vtkArrowSource.h>
#include <vtkAxis.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkGlyph3D.h>
#include <vtkLookupTable.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkScalarBarActor.h>
#include <vtkSphereSource.h>
#include <vtkBrush.h>
#include <vtkChartLegend.h>
#include <vtkChartXY.h>
#include <vtkContextActor.h>
#include <vtkContextScene.h>
#include <vtkDoubleArray.h>
#include <vtkNew.h>
#include <vtkPen.h>
#include <vtkPlotLine.h>
#include <vtkPlotPoints.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkStringArray.h>
#include <vtkTable.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

namespace sphx::scenes {

using detail::setColour;
using detail::styleText;

namespace {

// DejaVu Sans carries the Greek letters and symbols the labels use (γ, Θ, ∇, ρ, ∛); VTK's built-in
// Arial does not.
const char* fontFile() {
  static const std::string path = [] {
    for (const char* p : {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/dejavu/DejaVuSans.ttf"})
      if (std::filesystem::exists(p)) return std::string(p);
    return std::string();
  }();
  return path.empty() ? nullptr : path.c_str();
}


int penType(Dash d) {
  switch (d) {
    case Dash::Solid: return vtkPen::SOLID_LINE;
    case Dash::Dashed: return vtkPen::DASH_LINE;
    case Dash::DashDot: return vtkPen::DASH_DOT_LINE;
    case Dash::Dotted: return vtkPen::DOT_LINE;
  }
  return vtkPen::SOLID_LINE;
}

// A value as an axis draws it: raised to the axis's floor, if it has one.
double floored(const Axis& ax, double v) { return ax.floor && std::isfinite(v) ? std::max(v, *ax.floor) : v; }

// A fitted range for the data of one axis: finite values (and > 0 on a log axis), padded a little.
std::array<double, 2> fitRange(const Panel& p, bool xAxis) {
  const Axis& ax = xAxis ? p.x : p.y;
  if (ax.range) return *ax.range;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Series& s : p.series)
    for (const double raw : xAxis ? s.x : s.y) {
      const double v = floored(ax, raw);
      if (std::isfinite(v) && (!ax.log || v > 0.0)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
  if (!(lo <= hi)) return ax.log ? std::array<double, 2>{0.1, 10.0} : std::array<double, 2>{0.0, 1.0};
  // A legend sits in the top right corner: leave it headroom above the data.
  const double headroom = !xAxis && p.legend && (p.legendCorner == Corner::TopRight || p.legendCorner == Corner::TopLeft) ? 0.2 : 0.0;
  if (ax.log) {
    double a = std::log10(lo), b = std::log10(hi);
    if (b - a < 0.3) {
      a -= 0.15;
      b += 0.15;
    }
    const double pad = 0.04 * (b - a);
    return {std::pow(10.0, a - pad), std::pow(10.0, b + pad + headroom * (b - a))};
  }
  if (hi - lo < 1e-300) {
    const double d = std::max(std::abs(lo), 1.0) * 0.5;
    return {lo - d, hi + d};
  }
  const double pad = 0.05 * (hi - lo);
  return {lo - pad, hi + pad + headroom * (hi - lo)};
}

vtkSmartPointer<vtkTable> tableOf(const Series& s, const Axis& xa, const Axis& ya) {
  vtkNew<vtkDoubleArray> x, y;
  x->SetName("x");
  y->SetName(s.name.empty() ? "y" : s.name.c_str());
  const bool pairs = s.kind == Series::Kind::Segments;
  const std::size_t step = pairs ? 2 : 1;
  auto ok = [&](std::size_t i) {
    const double vx = floored(xa, s.x[i]), vy = floored(ya, s.y[i]);
    return std::isfinite(vx) && std::isfinite(vy) && (!xa.log || vx > 0.0) && (!ya.log || vy > 0.0);
  };
  for (std::size_t i = 0; i + step - 1 < s.x.size(); i += step) {
    if (!ok(i) || (pairs && !ok(i + 1))) continue;  // undefined values are never drawn
    for (std::size_t k = i; k < i + step; ++k) {
      x->InsertNextValue(floored(xa, s.x[k]));
      y->InsertNextValue(floored(ya, s.y[k]));
    }
  }
  auto t = vtkSmartPointer<vtkTable>::New();
  t->AddColumn(x);
  t->AddColumn(y);
  return t;
}

// Ticks for a log axis: the decades, with 2 and 5 in between where the axis has room.
void logTicks(vtkAxis* axis, double lo, double hi, double pixels) {
  vtkNew<vtkDoubleArray> pos;
  vtkNew<vtkStringArray> labels;
  const int d0 = static_cast<int>(std::floor(std::log10(lo))), d1 = static_cast<int>(std::ceil(std::log10(hi)));
  int decades = 0;
  for (int d = d0; d <= d1; ++d) decades += std::pow(10.0, d) >= lo && std::pow(10.0, d) <= hi;
  // 2 and 5 as well where there is room for them: few decades, or a long axis.
  const bool room = decades < 2 || (decades < 4 && pixels / decades > 150.0);
  const std::vector<double> mantissas = room ? std::vector<double>{1, 2, 5} : std::vector<double>{1};
  for (int d = d0; d <= d1; ++d)
    for (const double m : mantissas) {
      const double v = m * std::pow(10.0, d);
      if (v < lo || v > hi) continue;
      pos->InsertNextValue(std::log10(v));  // a log axis places ticks in log10 units
      std::array<char, 32> buf{};
      std::snprintf(buf.data(), buf.size(), "%g", v);
      labels->InsertNextValue(buf.data());
    }
  axis->SetCustomTickPositions(pos, labels);
}

}  // namespace

namespace detail {

void styleText(vtkTextProperty* t, int size, bool bold) {
  if (const char* f = fontFile()) {
    t->SetFontFamily(VTK_FONT_FILE);
    t->SetFontFile(f);
  }
  t->SetFontSize(size);
  t->SetBold(bold);
  t->SetColor(0.1, 0.1, 0.1);
}

// A perceptually uniform sequential map (viridis, without its palest yellow that vanishes on white).
vtkSmartPointer<vtkLookupTable> sequentialTable(const ColourScale& scale) {
  static constexpr std::array<std::array<double, 3>, 6> stops = {{{0.267, 0.005, 0.329},
                                                                 {0.254, 0.265, 0.530},
                                                                 {0.164, 0.471, 0.558},
                                                                 {0.135, 0.659, 0.518},
                                                                 {0.478, 0.821, 0.318},
                                                                 {0.850, 0.860, 0.150}}};
  auto lut = vtkSmartPointer<vtkLookupTable>::New();
  constexpr int n = 256;
  lut->SetNumberOfTableValues(n);
  lut->SetRange(scale.lo, scale.hi);
  if (scale.log) lut->SetScaleToLog10();
  lut->Build();
  for (int i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / (n - 1) * (stops.size() - 1);
    const auto k = std::min<std::size_t>(static_cast<std::size_t>(t), stops.size() - 2);
    const double f = t - static_cast<double>(k);
    lut->SetTableValue(i, stops[k][0] + f * (stops[k + 1][0] - stops[k][0]), stops[k][1] + f * (stops[k + 1][1] - stops[k][1]),
                       stops[k][2] + f * (stops[k + 1][2] - stops[k][2]), 1.0);
  }
  return lut;
}

void setColour(vtkProperty* p, Colour c) {
  const auto v = rgb(c);
  p->SetColor(v[0] / 255.0, v[1] / 255.0, v[2] / 255.0);
}

}  // namespace detail

struct FigureView::Impl {
  Figure figure;
  FigureStyle style;
  vtkNew<vtkRenderer> renderer;
  vtkNew<vtkContextActor> actor;
  vtkNew<vtkTextActor> title, footnote;
  std::vector<vtkSmartPointer<vtkChartXY>> charts;
  std::vector<std::array<double, 4>> plotRects;  // x, y, w, h in pixels
  int width = 1200, height = 800;
  std::string wrapped;
  Scene3DProps scene3d;  // the 3-D part, when the figure has one

  // Sizes of the 3-D part's text and points for the window.
  void layout3d(double s) {
    // Over a 3-D part the title and footnote keep a white ground, so points behind them do not blur them.
    for (vtkTextActor* t : {title.GetPointer(), footnote.GetPointer()}) {
      t->GetTextProperty()->SetBackgroundColor(1.0, 1.0, 1.0);
      t->GetTextProperty()->SetBackgroundOpacity(figure.scene3d ? 0.85 : 0.0);
    }
    if (figure.scene3d) scene3d.layout(*figure.scene3d, s, width, height);
  }

  // Breaks the text at spaces into lines of at most `columns` characters; returns the line count.
  int wrap(const std::string& text, std::size_t columns) {
    wrapped.clear();
    int lines = text.empty() ? 0 : 1;
    std::size_t lineStart = 0, lastSpace = std::string::npos;
    for (std::size_t i = 0; i < text.size(); ++i) {
      wrapped += text[i];
      if (text[i] == ' ') lastSpace = wrapped.size() - 1;
      // Count code points, not bytes, so Greek letters take one column.
      std::size_t cols = 0;
      for (std::size_t k = lineStart; k < wrapped.size(); ++k) cols += (static_cast<unsigned char>(wrapped[k]) & 0xC0U) != 0x80U;
      if (cols > columns && lastSpace != std::string::npos && lastSpace > lineStart) {
        wrapped[lastSpace] = '\n';
        lineStart = lastSpace + 1;
        lastSpace = std::string::npos;
        ++lines;
      }
    }
    return lines;
  }

  Impl() {
    renderer->AddActor(scene3d.halo());
    renderer->SetBackground(1.0, 1.0, 1.0);
    renderer->AddActor(actor);
    renderer->AddActor2D(title);
    renderer->AddActor2D(footnote);
    renderer->AddActor2D(scene3d.colourBar());
    title->GetTextProperty()->SetJustificationToCentered();
    title->GetTextProperty()->SetVerticalJustificationToTop();
    footnote->GetTextProperty()->SetJustificationToLeft();
    footnote->GetTextProperty()->SetVerticalJustificationToBottom();
  }

  // Whether `next` has the panels and series of the shown figure, so the charts can be kept and only
  // their data, titles and ranges replaced. A new chart costs its first render (text textures, layout)
  // again, which in software GL is most of a frame.
  bool sameShape(const Figure& next) const {
    if (charts.empty() || next.rows != figure.rows || next.cols != figure.cols || next.panels.size() != figure.panels.size())
      return false;
    for (std::size_t i = 0; i < next.panels.size(); ++i) {
      const Panel &a = figure.panels[i], &b = next.panels[i];
      if (a.series.size() != b.series.size() || a.legend != b.legend || a.legendCorner != b.legendCorner) return false;
      for (std::size_t k = 0; k < a.series.size(); ++k)
        if (a.series[k].kind != b.series[k].kind || a.series[k].name.empty() != b.series[k].name.empty()) return false;
    }
    return true;
  }

  // Keeps every chart and plot; replaces the data and the text.
  void update() {
    for (std::size_t i = 0; i < figure.panels.size(); ++i) {
      const Panel& p = figure.panels[i];
      vtkChartXY* chart = charts[i];
      chart->SetTitle(p.title);
      for (std::size_t k = 0; k < p.series.size(); ++k) styleSeries(chart->GetPlot(static_cast<vtkIdType>(k)), p.series[k], p);
    }
    title->SetInput(figure.title.c_str());
    layout();
  }

  static void styleSeries(vtkPlot* plot, const Series& s, const Panel& p) {
    const auto c = rgb(s.colour);
    plot->SetInputData(tableOf(s, p.x, p.y), 0, 1);
    plot->SetLabel(s.name);
    plot->SetLegendVisibility(!s.name.empty());
    plot->SetColor(c[0], c[1], c[2], 255);
    plot->SetWidth(s.width);
    plot->GetPen()->SetLineType(penType(s.dash));
    if (auto* pts = vtkPlotPoints::SafeDownCast(plot); pts != nullptr && s.kind == Series::Kind::Points) {
      pts->SetMarkerStyle(s.marker == Marker::Cross ? vtkPlotPoints::CROSS : vtkPlotPoints::CIRCLE);
      pts->SetMarkerSize(s.width);
    }
    if (auto* line = vtkPlotLine::SafeDownCast(plot)) {
      line->SetMarkerStyle(vtkPlotPoints::NONE);
      line->SetPolyLine(s.kind != Series::Kind::Segments);
    }
  }

  void rebuild() {
    vtkContextScene* scene = actor->GetScene();
    scene->ClearItems();
    charts.clear();
    for (const Panel& p : figure.panels) {
      auto chart = vtkSmartPointer<vtkChartXY>::New();
      chart->SetAutoSize(false);
      chart->SetLayoutStrategy(vtkChart::AXES_TO_RECT);
      chart->SetTitle(p.title);
      chart->SetShowLegend(p.legend);
      const bool left = p.legendCorner == Corner::TopLeft || p.legendCorner == Corner::BottomLeft;
      const bool top = p.legendCorner == Corner::TopLeft || p.legendCorner == Corner::TopRight;
      chart->GetLegend()->SetHorizontalAlignment(left ? vtkChartLegend::LEFT : vtkChartLegend::RIGHT);
      chart->GetLegend()->SetVerticalAlignment(top ? vtkChartLegend::TOP : vtkChartLegend::BOTTOM);
      chart->GetLegend()->GetBrush()->SetColor(255, 255, 255, 230);
      chart->GetLegend()->SetDragEnabled(false);
      for (const Series& s : p.series)
        styleSeries(chart->AddPlot(s.kind == Series::Kind::Points ? vtkChart::POINTS : vtkChart::LINE), s, p);
      scene->AddItem(chart);
      charts.push_back(chart);
    }
    title->SetInput(figure.title.c_str());
    layout();
  }

  void layout() {
    // Fonts follow the area (1 at 1200×800), so a narrow window in the explorer keeps readable text.
    const double s = std::clamp(std::sqrt(width / 1200.0 * (height / 800.0)), 0.7, 4.0) * style.fontScale;
    auto px = [&](double v) { return static_cast<int>(std::lround(v * s)); };
    layout3d(s);
    // The title on one line: smaller where the window (or presentation mode's font scale) would clip it.
    std::size_t chars = 0;
    for (const unsigned char ch : figure.title) chars += (ch & 0xC0U) != 0x80U ? 1U : 0U;  // code points
    const int fits = static_cast<int>((width - px(24)) / (0.58 * static_cast<double>(std::max<std::size_t>(chars, 1))));
    styleText(title->GetTextProperty(), std::max(8, std::min(px(22), fits)), true);
    title->SetPosition(width / 2.0, height - px(10));
    styleText(footnote->GetTextProperty(), px(13));
    footnote->GetTextProperty()->SetColor(0.35, 0.35, 0.35);
    const int footLines = wrap(figure.footnote, static_cast<std::size_t>(std::max(20.0, (width - px(24)) / (0.56 * px(13)))));
    footnote->SetInput(wrapped.c_str());
    footnote->SetPosition(px(12), px(6));
    const double top = height - px(46), bottom = px(8) + footLines * px(17);
    const double cellW = static_cast<double>(width) / figure.cols;
    const double cellH = (top - bottom) / figure.rows;
    const double ml = px(84), mr = px(18), mt = px(34), mb = px(58);
    plotRects.assign(figure.panels.size(), {});
    for (std::size_t i = 0; i < figure.panels.size(); ++i) {
      const Panel& p = figure.panels[i];
      vtkChartXY* chart = charts[i];
      const double x = p.col * cellW + (p.y.visible ? ml : px(18));
      const double y = top - (p.row + 1) * cellH + mb;
      const double w = std::max(cellW - (x - p.col * cellW) - mr, 10.0);
      const double h = std::max(cellH - mb - mt, 10.0);
      plotRects[i] = {x, y, w, h};
      chart->SetSize(vtkRectf(static_cast<float>(x), static_cast<float>(y), static_cast<float>(w), static_cast<float>(h)));
      styleText(chart->GetTitleProperties(), px(16), true);
      styleText(chart->GetLegend()->GetLabelProperties(), px(14));
      chart->GetLegend()->SetLabelSize(px(14));
      std::array<double, 2> xr = fitRange(p, true), yr = fitRange(p, false);
      if (p.equalAspect && !p.x.log && !p.y.log) {
        const double ux = (xr[1] - xr[0]) / w;  // data units per pixel along x
        yr[0] = yr[1] - ux * h;  // x is kept; y follows from the top down (the arrows hang from y = 0)
      }
      for (const int which : {vtkAxis::BOTTOM, vtkAxis::LEFT}) {
        const bool isX = which == vtkAxis::BOTTOM;
        const Axis& a = isX ? p.x : p.y;
        const auto& r = isX ? xr : yr;
        vtkAxis* axis = chart->GetAxis(which);
        axis->SetTitle(a.label);
        axis->SetLogScale(a.log);
        axis->SetBehavior(vtkAxis::FIXED);
        axis->SetUnscaledRange(r[0], r[1]);
        if (a.log) {
          logTicks(axis, r[0], r[1], isX ? w : h);
        } else if (!a.ticks.empty()) {
          vtkNew<vtkDoubleArray> pos;
          vtkNew<vtkStringArray> labels;
          for (const double t : a.ticks) {
            pos->InsertNextValue(t);
            std::array<char, 32> b{};
            std::snprintf(b.data(), b.size(), "%g", t);
            labels->InsertNextValue(b.data());
          }
          axis->SetCustomTickPositions(pos, labels);
        } else {
          axis->SetCustomTickPositions(nullptr, nullptr);
        }
        axis->SetLabelsVisible(a.visible);
        axis->SetTicksVisible(a.visible);
        axis->SetAxisVisible(a.visible);
        axis->SetGridVisible(a.visible);
        axis->GetGridPen()->SetColor(225, 225, 225, 255);
        styleText(axis->GetTitleProperties(), px(15));
        styleText(axis->GetLabelProperties(), px(13));
      }
    }
    if (style.dark) applyDark();
  }

  // Light ink on a dark ground: every text, axis, grid and legend the layout has just styled, and the
  // black series (the exact field, the references) drawn light. The palette's colours keep their hue.
  void applyDark() {
    const double ink[3] = {0.88, 0.88, 0.88}, soft[3] = {0.68, 0.68, 0.68};
    renderer->SetBackground(0.13, 0.13, 0.14);
    auto text = [&](vtkTextProperty* t, const double* c) {
      t->SetColor(c[0], c[1], c[2]);
      t->SetBackgroundColor(0.13, 0.13, 0.14);
    };
    text(title->GetTextProperty(), ink);
    text(footnote->GetTextProperty(), soft);
    for (const auto& t : scene3d.legend()) text(t->GetTextProperty(), ink);
    text(scene3d.colourBar()->GetTitleTextProperty(), ink);
    text(scene3d.colourBar()->GetLabelTextProperty(), ink);
    for (std::size_t i = 0; i < charts.size(); ++i) {
      vtkChartXY* chart = charts[i];
      text(chart->GetTitleProperties(), ink);
      text(chart->GetLegend()->GetLabelProperties(), ink);
      chart->GetLegend()->GetBrush()->SetColor(34, 34, 36, 230);
      chart->GetLegend()->GetPen()->SetColor(150, 150, 150, 255);
      for (const int which : {vtkAxis::BOTTOM, vtkAxis::LEFT}) {
        vtkAxis* axis = chart->GetAxis(which);
        text(axis->GetTitleProperties(), ink);
        text(axis->GetLabelProperties(), ink);
        axis->GetPen()->SetColor(200, 200, 200, 255);
        axis->GetGridPen()->SetColor(60, 60, 64, 255);
      }
      const Panel& p = figure.panels[i];
      for (std::size_t k = 0; k < p.series.size() && k < static_cast<std::size_t>(chart->GetNumberOfPlots()); ++k)
        if (p.series[k].colour == Colour::Black) chart->GetPlot(static_cast<vtkIdType>(k))->SetColor(225, 225, 225, 255);
    }
    for (const auto& prop : scene3d.props())
      if (auto* a = vtkActor::SafeDownCast(prop); a != nullptr) {
        double c[3];
        a->GetProperty()->GetColor(c);
        if (c[0] < 0.05 && c[1] < 0.05 && c[2] < 0.05) a->GetProperty()->SetColor(0.9, 0.9, 0.9);
      }
  }

  // Back to the publication style (a light figure after a dark one): what rebuild() and layout() set.
  void applyLight() {
    renderer->SetBackground(1.0, 1.0, 1.0);
    for (const auto& chart : charts) {
      chart->GetLegend()->GetBrush()->SetColor(255, 255, 255, 230);
      chart->GetLegend()->GetPen()->SetColor(0, 0, 0, 255);
      for (const int which : {vtkAxis::BOTTOM, vtkAxis::LEFT}) chart->GetAxis(which)->GetPen()->SetColor(0, 0, 0, 255);
    }
  }
};

FigureView::FigureView() : m_impl(std::make_unique<Impl>()) {}
FigureView::~FigureView() = default;

void FigureView::setFigure(const Figure& figure) {
  validate(figure);
  const bool keep = m_impl->sameShape(figure);
  m_impl->figure = figure;
  if (keep) {
    m_impl->update();
  } else {
    m_impl->rebuild();
  }
  m_impl->scene3d.build(m_impl->renderer, m_impl->figure.scene3d);
  m_impl->layout();
}

bool FigureView::setHighlight(std::size_t index) {
  return m_impl->scene3d.setHighlight(index, m_impl->figure.scene3d);
}

void FigureView::resize(int w, int h) {
  m_impl->width = std::max(w, 16);
  m_impl->height = std::max(h, 16);
  if (!m_impl->charts.empty() || !m_impl->figure.title.empty()) m_impl->layout();
}

vtkRenderer* FigureView::renderer() const { return m_impl->renderer; }

void FigureView::setStyle(const FigureStyle& style) {
  if (!(style.fontScale >= 0.5 && style.fontScale <= 3.0)) throw std::invalid_argument("font scale must lie in [0.5, 3]");
  if (style == m_impl->style) return;
  const bool wasDark = m_impl->style.dark;
  m_impl->style = style;
  if (m_impl->charts.empty() && m_impl->figure.title.empty()) return;
  if (wasDark && !style.dark) {
    // Colours the dark pass replaced are set again by a rebuild of the same figure.
    m_impl->rebuild();
    m_impl->scene3d.build(m_impl->renderer, m_impl->figure.scene3d);
    m_impl->applyLight();
  }
  m_impl->layout();
}

const FigureStyle& FigureView::style() const { return m_impl->style; }

bool FigureView::has3d() const { return m_impl->figure.scene3d.has_value(); }

void FigureView::orbit(double dx, double dy) {
  if (!has3d()) return;
  vtkCamera* cam = m_impl->renderer->GetActiveCamera();
  // As vtkInteractorStyleTrackballCamera: a drag across the window turns the view by about 180°.
  const double perPixel = 180.0 / std::max(1, std::min(m_impl->width, m_impl->height));
  cam->Azimuth(-dx * perPixel);
  cam->Elevation(-dy * perPixel);
  cam->OrthogonalizeViewUp();
  m_impl->renderer->ResetCameraClippingRange();
}

void FigureView::zoom(double factor) {
  if (!has3d() || !(factor > 0.0)) return;
  vtkCamera* cam = m_impl->renderer->GetActiveCamera();
  // Not nearer than a tenth of the set-up distance, nor farther than five times it.
  const double d = cam->GetDistance(), d0 = std::sqrt([&] {
    double sum = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double v = m_impl->scene3d.camera().position[i] - m_impl->scene3d.camera().focalPoint[i];
      sum += v * v;
    }
    return sum;
  }());
  const double target = std::clamp(d / factor, 0.1 * d0, 5.0 * d0);
  cam->Dolly(d / target);
  m_impl->renderer->ResetCameraClippingRange();
}

FigureView::Hit FigureView::hitTest(int px, int py) const {
  if (has3d()) {
    Hit hit;
    const double s = std::clamp(std::sqrt(m_impl->width / 1200.0 * (m_impl->height / 800.0)), 0.7, 4.0);
    double best = 25.0 * s;
    vtkRenderer* ren = m_impl->renderer;
    for (std::size_t i = 0; i < m_impl->scene3d.anchors().size(); ++i) {
      const auto& a = m_impl->scene3d.anchors()[i];
      ren->SetWorldPoint(a[0], a[1], a[2], 1.0);
      ren->WorldToDisplay();
      const double* d = ren->GetDisplayPoint();
      const double dist = std::hypot(d[0] - px, d[1] - py);
      if (dist < best) {
        best = dist;
        hit.panel = 0;
        hit.x = static_cast<double>(i);
      }
    }
    return hit;
  }
  for (std::size_t i = 0; i < m_impl->plotRects.size(); ++i) {
    const auto& r = m_impl->plotRects[i];
    if (px < r[0] || px > r[0] + r[2] || py < r[1] || py > r[1] + r[3]) continue;
    Hit hit;
    hit.panel = static_cast<int>(i);
    vtkAxis* ax = m_impl->charts[i]->GetAxis(vtkAxis::BOTTOM);
    vtkAxis* ay = m_impl->charts[i]->GetAxis(vtkAxis::LEFT);
    auto map = [](vtkAxis* a, double f) {
      const double lo = a->GetMinimum(), hi = a->GetMaximum();  // log10 values on a log axis
      const double v = lo + f * (hi - lo);
      return a->GetLogScale() ? std::pow(10.0, v) : v;
    };
    hit.x = map(ax, (px - r[0]) / r[2]);
    hit.y = map(ay, (py - r[1]) / r[3]);
    return hit;
  }
  return {};
}

}  // namespace sphx::scenes
