#pragma once
// Private to vtk_figure.cpp: the VTK props of a figure's 3-D part (Scene3D): the points with their
// colour bar, the shells and their equators, the arrow sets and their legend lines, the camera it was
// set up with, and the halo at the selected probe.
#include <vtkActor.h>
#include <vtkNew.h>
#include <vtkProp.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkSmartPointer.h>
#include <vtkSphereSource.h>
#include <vtkTextActor.h>

#include <array>
#include <optional>
#include <vector>

#include "figure.hpp"

class vtkLookupTable;
class vtkProperty;
class vtkTextProperty;

namespace sphx::scenes {

namespace detail {
// The figures' text style (DejaVu Sans where present), colour map and palette (vtk_figure.cpp).
void styleText(vtkTextProperty* t, int size, bool bold = false);
vtkSmartPointer<vtkLookupTable> sequentialTable(const ColourScale& scale);
void setColour(vtkProperty* p, Colour c);
}  // namespace detail

class Scene3DProps {
 public:
  Scene3DProps();
  // Replaces the props with those of `scene` (none when empty); keeps the camera where the mouse left
  // it if the scene asks for the same one as before.
  void build(vtkRenderer* renderer, const std::optional<Scene3D>& scene);
  // Sizes of the text, points and colour bar for a window of width × height at scale s.
  void layout(const Scene3D& sc, double s, int width, int height);
  // The halo at probe `index`'s arrow base; whether the picture changed (a frame need not be redrawn
  // for the halo it already shows).
  bool setHighlight(std::size_t index, const std::optional<Scene3D>& scene);

  vtkActor* halo() { return m_halo; }
  vtkScalarBarActor* colourBar() { return m_colourBar; }
  const std::vector<vtkSmartPointer<vtkProp>>& props() const { return m_props; }
  const std::vector<vtkSmartPointer<vtkTextActor>>& legend() const { return m_legend; }
  const std::vector<std::array<double, 3>>& anchors() const { return m_anchors; }  // the probes' arrow bases
  const Camera3D& camera() const { return *m_camera; }  // the one set up (valid while a scene is shown)

 private:
  void clear(vtkRenderer* renderer);
  void placeHalo(const std::optional<Scene3D>& scene);

  std::size_t m_highlighted = static_cast<std::size_t>(-1);
  vtkNew<vtkSphereSource> m_haloSource;
  vtkNew<vtkActor> m_halo;
  vtkNew<vtkScalarBarActor> m_colourBar;
  std::vector<vtkSmartPointer<vtkProp>> m_props;
  std::vector<vtkSmartPointer<vtkActor>> m_points;  // point sizes follow the window
  std::vector<vtkSmartPointer<vtkTextActor>> m_legend;
  std::vector<std::array<double, 3>> m_anchors;
  std::optional<Camera3D> m_camera;
};

}  // namespace sphx::scenes
