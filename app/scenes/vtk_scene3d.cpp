#include "vtk_scene3d.hpp"

#include <vtkArrowSource.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkDoubleArray.h>
#include <vtkGlyph3D.h>
#include <vtkLookupTable.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkTextProperty.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace sphx::scenes {

using detail::sequentialTable;
using detail::setColour;
using detail::styleText;

namespace {
bool sameCamera(const Camera3D& a, const Camera3D& b) {
  return a.position == b.position && a.focalPoint == b.focalPoint && a.viewUp == b.viewUp && a.viewAngle == b.viewAngle;
}
}  // namespace

Scene3DProps::Scene3DProps() {
  m_haloSource->SetThetaResolution(24);
  m_haloSource->SetPhiResolution(16);
  vtkNew<vtkPolyDataMapper> haloMapper;
  haloMapper->SetInputConnection(m_haloSource->GetOutputPort());
  m_halo->SetMapper(haloMapper);
  m_halo->GetProperty()->SetRepresentationToWireframe();
  setColour(m_halo->GetProperty(), Colour::SkyBlue);
  m_halo->GetProperty()->SetLineWidth(3.0F);
  m_halo->SetVisibility(0);
  m_colourBar->SetVisibility(0);
}

void Scene3DProps::clear(vtkRenderer* renderer) {
  for (const auto& prop : m_props) renderer->RemoveViewProp(prop);
  for (const auto& t : m_legend) renderer->RemoveViewProp(t);
  m_props.clear();
  m_points.clear();
  m_legend.clear();
  m_anchors.clear();
  m_colourBar->SetVisibility(0);
}

void Scene3DProps::build(vtkRenderer* renderer, const std::optional<Scene3D>& scene) {
  clear(renderer);
  if (scene) {
    const Scene3D& sc = *scene;
    // Points, coloured through the scale if they have scalars.
    {
      vtkNew<vtkPoints> pts;
      pts->SetDataTypeToDouble();
      const auto n = static_cast<vtkIdType>(sc.points.xyz.size() / 3);
      pts->SetNumberOfPoints(n);
      vtkNew<vtkCellArray> verts;
      for (vtkIdType i = 0; i < n; ++i) {
        pts->SetPoint(i, sc.points.xyz[3 * i], sc.points.xyz[3 * i + 1], sc.points.xyz[3 * i + 2]);
        verts->InsertNextCell(1, &i);
      }
      vtkNew<vtkPolyData> poly;
      poly->SetPoints(pts);
      poly->SetVerts(verts);
      vtkNew<vtkPolyDataMapper> mapper;
      mapper->SetInputData(poly);
      auto prop = vtkSmartPointer<vtkActor>::New();
      if (!sc.points.scalar.empty() && sc.scale) {
        vtkNew<vtkDoubleArray> values;
        values->SetName("colour");
        values->SetNumberOfValues(n);
        // NaN (an undefined error) takes the table's NaN colour; a log scale clamps 0 to its bottom.
        for (vtkIdType i = 0; i < n; ++i) values->SetValue(i, sc.points.scalar[static_cast<std::size_t>(i)]);
        poly->GetPointData()->SetScalars(values);
        auto lut = sequentialTable(*sc.scale);
        lut->SetNanColor(0.6, 0.6, 0.6, 1.0);
        mapper->SetLookupTable(lut);
        mapper->SetScalarRange(sc.scale->lo, sc.scale->hi);
        mapper->UseLookupTableScalarRangeOn();
        mapper->ScalarVisibilityOn();
        m_colourBar->SetLookupTable(lut);
        m_colourBar->SetTitle(sc.scale->label.c_str());
        m_colourBar->SetVisibility(1);
      } else {
        mapper->ScalarVisibilityOff();
        setColour(prop->GetProperty(), sc.points.colour);
      }
      prop->SetMapper(mapper);
      prop->GetProperty()->SetRenderPointsAsSpheres(true);
      m_points.push_back(prop);
      m_props.push_back(prop);
    }
    for (const Sphere3D& sp : sc.spheres) {
      vtkNew<vtkSphereSource> src;
      src->SetCenter(sp.centre[0], sp.centre[1], sp.centre[2]);
      src->SetRadius(sp.radius);
      src->SetThetaResolution(72);
      src->SetPhiResolution(48);
      vtkNew<vtkPolyDataMapper> mapper;
      mapper->SetInputConnection(src->GetOutputPort());
      auto prop = vtkSmartPointer<vtkActor>::New();
      prop->SetMapper(mapper);
      setColour(prop->GetProperty(), sp.colour);
      prop->GetProperty()->SetOpacity(sp.opacity);
      // A translucent shell shows its near face only, so what lies inside it is seen through one layer.
      if (sp.opacity < 1.0) prop->GetProperty()->BackfaceCullingOn();
      prop->GetProperty()->SetAmbient(0.35);
      prop->GetProperty()->SetDiffuse(0.65);
      m_props.push_back(prop);
      if (sp.opacity < 1.0) {
        // Its equator, so the eye sees the sphere's tilt and depth.
        vtkNew<vtkPoints> ring;
        ring->SetDataTypeToDouble();
        constexpr int segments = 180;
        vtkNew<vtkCellArray> line;
        line->InsertNextCell(segments + 1);
        for (int i = 0; i <= segments; ++i) {
          const double t = 2.0 * 3.14159265358979323846 * i / segments;
          line->InsertCellPoint(ring->InsertNextPoint(sp.centre[0] + sp.radius * std::cos(t),
                                                      sp.centre[1] + sp.radius * std::sin(t), sp.centre[2]));
        }
        vtkNew<vtkPolyData> poly;
        poly->SetPoints(ring);
        poly->SetLines(line);
        vtkNew<vtkPolyDataMapper> ringMapper;
        ringMapper->SetInputData(poly);
        auto ringActor = vtkSmartPointer<vtkActor>::New();
        ringActor->SetMapper(ringMapper);
        setColour(ringActor->GetProperty(), sp.colour);
        ringActor->GetProperty()->SetLineWidth(1.5F);
        ringActor->GetProperty()->LightingOff();
        m_props.push_back(ringActor);
      }
    }
    for (std::size_t k = 0; k < sc.arrows.size(); ++k) {
      const Arrows3D& a = sc.arrows[k];
      vtkNew<vtkPoints> pts;
      pts->SetDataTypeToDouble();
      vtkNew<vtkDoubleArray> vec;
      vec->SetName("vector");
      vec->SetNumberOfComponents(3);
      for (std::size_t i = 0; i + 2 < a.base.size(); i += 3) {
        const double v[3] = {a.vector[i], a.vector[i + 1], a.vector[i + 2]};
        if (!(std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]))) continue;  // undefined: not drawn
        pts->InsertNextPoint(a.base[i], a.base[i + 1], a.base[i + 2]);
        vec->InsertNextTuple(v);
      }
      if (k == 0)
        for (std::size_t i = 0; i + 2 < a.base.size(); i += 3) m_anchors.push_back({a.base[i], a.base[i + 1], a.base[i + 2]});
      vtkNew<vtkPolyData> poly;
      poly->SetPoints(pts);
      poly->GetPointData()->SetVectors(vec);
      vtkNew<vtkArrowSource> arrow;
      arrow->SetTipResolution(16);
      arrow->SetShaftResolution(12);
      // The first set (the exact field) as a wide translucent ghost, the later ones (SPH) solid and
      // narrower inside it: where they agree the SPH arrow fills the ghost, where not both show.
      const bool ghost = k == 0 && sc.arrows.size() > 1;
      arrow->SetShaftRadius(ghost ? 0.055 : 0.03);
      arrow->SetTipRadius(ghost ? 0.13 : 0.09);
      arrow->SetTipLength(0.3);
      vtkNew<vtkGlyph3D> glyph;
      glyph->SetSourceConnection(arrow->GetOutputPort());
      glyph->SetInputData(poly);
      glyph->SetVectorModeToUseVector();
      glyph->SetScaleModeToScaleByVector();
      glyph->SetScaleFactor(a.scale);
      glyph->OrientOn();
      vtkNew<vtkPolyDataMapper> mapper;
      mapper->SetInputConnection(glyph->GetOutputPort());
      mapper->ScalarVisibilityOff();
      auto prop = vtkSmartPointer<vtkActor>::New();
      prop->SetMapper(mapper);
      setColour(prop->GetProperty(), a.colour);
      if (ghost) prop->GetProperty()->SetOpacity(0.35);
      m_props.push_back(prop);
      auto t = vtkSmartPointer<vtkTextActor>::New();
      t->SetInput(("━━  " + a.name).c_str());
      m_legend.push_back(t);
    }
    for (const std::string& note : sc.notes) {
      auto t = vtkSmartPointer<vtkTextActor>::New();
      t->SetInput(note.c_str());
      m_legend.push_back(t);
    }
    for (const auto& prop : m_props) renderer->AddViewProp(prop);
    for (const auto& t : m_legend) renderer->AddActor2D(t);
    if (!m_camera || !sameCamera(*m_camera, sc.camera)) {
      vtkCamera* cam = renderer->GetActiveCamera();
      cam->SetPosition(sc.camera.position.data());
      cam->SetFocalPoint(sc.camera.focalPoint.data());
      cam->SetViewUp(sc.camera.viewUp.data());
      cam->SetViewAngle(sc.camera.viewAngle);
      m_camera = sc.camera;
    }
    renderer->ResetCameraClippingRange();
  } else {
    m_camera.reset();
  }
  placeHalo(scene);
}

void Scene3DProps::layout(const Scene3D& sc, double s, int width, int height) {
  auto px = [&](double v) { return static_cast<int>(std::lround(v * s)); };
  for (const auto& a : m_points) a->GetProperty()->SetPointSize(static_cast<float>(static_cast<double>(sc.points.size) * s));
  const std::size_t nArrows = sc.arrows.size();
  for (std::size_t i = 0; i < m_legend.size(); ++i) {
    vtkTextProperty* t = m_legend[i]->GetTextProperty();
    styleText(t, px(i < nArrows ? 15 : 13));
    if (i < nArrows) {
      const auto c = rgb(sc.arrows[i].colour);
      t->SetColor(c[0] / 255.0, c[1] / 255.0, c[2] / 255.0);
    } else {
      t->SetColor(0.25, 0.25, 0.25);
    }
    t->SetVerticalJustificationToTop();
    t->SetBackgroundColor(1.0, 1.0, 1.0);  // readable over the points
    t->SetBackgroundOpacity(0.85);
    m_legend[i]->SetPosition(px(16), height - px(56) - static_cast<double>(i) * px(22));
  }
  m_colourBar->SetOrientationToVertical();
  // A log scale labels its decades (the scene gives whole decades), a linear one four values.
  const auto& cs = sc.scale;
  m_colourBar->SetNumberOfLabels(cs && cs->log ? std::clamp(static_cast<int>(std::lround(std::log10(cs->hi / cs->lo))) + 1, 2, 8) : 4);
  m_colourBar->SetLabelFormat(sc.scale && sc.scale->log ? "%-.2g" : "%-.1f");
  m_colourBar->SetUnconstrainedFontSize(true);
  styleText(m_colourBar->GetTitleTextProperty(), px(15));
  styleText(m_colourBar->GetLabelTextProperty(), px(13));
  m_colourBar->GetLabelTextProperty()->SetBackgroundColor(1.0, 1.0, 1.0);
  m_colourBar->GetLabelTextProperty()->SetBackgroundOpacity(0.85);
  m_colourBar->GetTitleTextProperty()->SetItalic(false);
  m_colourBar->GetLabelTextProperty()->SetItalic(false);
  m_colourBar->GetTitleTextProperty()->SetShadow(false);
  m_colourBar->GetLabelTextProperty()->SetShadow(false);
  m_colourBar->SetTextPositionToPrecedeScalarBar();
  m_colourBar->SetBarRatio(0.25);
  m_colourBar->GetPositionCoordinate()->SetCoordinateSystemToDisplay();
  m_colourBar->GetPositionCoordinate()->SetValue(width - px(215), height * 0.22);
  m_colourBar->SetWidth(static_cast<double>(px(170)) / width);
  m_colourBar->SetHeight(0.56);
}

bool Scene3DProps::setHighlight(std::size_t index, const std::optional<Scene3D>& scene) {
  const int wasOn = m_halo->GetVisibility();
  std::array<double, 3> centre{};
  m_haloSource->GetCenter(centre.data());
  const double radius = m_haloSource->GetRadius();
  m_highlighted = index;
  placeHalo(scene);
  if (m_halo->GetVisibility() != wasOn) return true;
  std::array<double, 3> now{};
  m_haloSource->GetCenter(now.data());
  return wasOn != 0 && (now != centre || m_haloSource->GetRadius() != radius);
}

// The halo at the highlighted probe's arrow base, sized by the scene (a 14th of its largest sphere).
void Scene3DProps::placeHalo(const std::optional<Scene3D>& scene) {
  const bool on = scene && !scene->arrows.empty() && 3 * m_highlighted + 2 < scene->arrows.front().base.size();
  m_halo->SetVisibility(on ? 1 : 0);
  if (!on) return;
  const auto& b = scene->arrows.front().base;
  double r = 0.0;
  for (const Sphere3D& s : scene->spheres) r = std::max(r, s.radius);
  m_haloSource->SetCenter(b[3 * m_highlighted], b[3 * m_highlighted + 1], b[3 * m_highlighted + 2]);
  m_haloSource->SetRadius(r > 0.0 ? r / 14.0 : 0.05);
}

}  // namespace sphx::scenes
