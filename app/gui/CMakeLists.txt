# sphx-gui: the Qt6 explorer. It shows the scenes of sphx_scenes through its own QOpenGLWidget bridge
# (VTK's Qt modules are Qt5-only on this platform and are never linked).
set(CMAKE_AUTOMOC ON)
add_library(sphx_gui_lib STATIC
  vtk_view.cpp
  computer.cpp
  param_panel.cpp
  probe_panel.cpp
  main_window.cpp
  latency.cpp
)
target_include_directories(sphx_gui_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sphx_gui_lib
  PUBLIC sphx_scenes Qt6::Widgets Qt6::OpenGLWidgets Qt6::Concurrent Qt6::Charts
  PRIVATE ${VTK_LIBRARIES})
sphx_set_warnings(sphx_gui_lib)
vtk_module_autoinit(TARGETS sphx_gui_lib MODULES ${VTK_LIBRARIES})

add_executable(sphx-gui main.cpp)
target_link_libraries(sphx-gui PRIVATE sphx_gui_lib)
sphx_set_warnings(sphx-gui)
target_compile_definitions(sphx-gui PRIVATE SPHX_VERSION="${PROJECT_VERSION}")

install(TARGETS sphx-gui RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/resources/sphx-gui.desktop DESTINATION ${CMAKE_INSTALL_DATADIR}/applications)
install(FILES ${PROJECT_SOURCE_DIR}/resources/sphx.svg DESTINATION ${CMAKE_INSTALL_DATADIR}/icons/hicolor/scalable/apps)
