# sphx_scenes: study results as VTK scenes, off-screen rendering and image comparison. VTK only, no Qt.
add_library(sphx_scenes STATIC
  figure.cpp
  workbench.cpp
  scene.cpp
  scene_common.cpp
  scene_overlay.cpp
  scene_min_error_profile.cpp
  scene_shell_stats.cpp
  scene_error_vs_h.cpp
  scene_direction_vs_ratio.cpp
  scene_double_kernel.cpp
  scene_error_vs_time.cpp
  scene_particles_3d.cpp
  scene_kernel_comparison.cpp
  presets.cpp
  table_csv.cpp
  vtk_figure.cpp
  vtk_scene3d.cpp
  image.cpp
  render.cpp
)
target_include_directories(sphx_scenes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sphx_scenes
  PUBLIC sphx_core
  PRIVATE ${VTK_LIBRARIES} nlohmann_json::nlohmann_json X11::X11 OpenMP::OpenMP_CXX)
target_compile_definitions(sphx_scenes PRIVATE SPHX_PRESET_DIR="${PROJECT_SOURCE_DIR}/resources/presets"
                                               SPHX_INSTALLED_PRESETS="${CMAKE_INSTALL_DATADIR}/sphx/presets")
sphx_set_warnings(sphx_scenes)
vtk_module_autoinit(TARGETS sphx_scenes MODULES ${VTK_LIBRARIES})

install(DIRECTORY ${PROJECT_SOURCE_DIR}/resources/presets DESTINATION ${CMAKE_INSTALL_DATADIR}/sphx
        FILES_MATCHING PATTERN "*.json")
