find_package(GTest REQUIRED)
include(GoogleTest)

# Display-free tests of the core: physics against analytic values, limits and a brute-force oracle.
add_executable(sphx_core_tests
  oracle/brute_force.cpp
  oracle/test_global_optimum.cpp
  core/test_kernel.cpp
  core/test_kernels.cpp
  core/test_plummer.cpp
  core/test_sampler.cpp
  core/test_errors.cpp
  core/test_estimators.cpp
  core/test_limits.cpp
  core/test_stats.cpp
  core/test_sweep.cpp
  core/test_sweep_kernels.cpp
  core/test_sweep_shared.cpp
  core/test_study_rescaling.cpp
  core/test_huge_pages.cpp
  core/test_probes.cpp
  core/test_stability.cpp
  core/test_bias.cpp
  core/test_cost.cpp
)
target_include_directories(sphx_core_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sphx_core_tests PRIVATE sphx_core GTest::gtest_main)
sphx_set_warnings(sphx_core_tests)
gtest_discover_tests(sphx_core_tests PROPERTIES LABELS "core" DISCOVERY_TIMEOUT 60)
# The whole-field engine's kernels exist per instruction set and are chosen at run time: the estimator
# and limit tests again under each narrower set (the default run takes the widest this CPU has).
foreach(isa avx2 sse2)
  add_test(NAME core.isa-${isa} COMMAND sphx_core_tests --gtest_filter=Estimators.*:Limits.*:Stability.*)
  set_tests_properties(core.isa-${isa} PROPERTIES LABELS "core" ENVIRONMENT "SPHX_ISA=${isa}")
endforeach()

# The usual-SPH pair lists come from the neighbour search; where it cannot vouch for a cluster's list the
# cluster walks on its own, and beyond 128 neighbours buildPairLists makes them: the estimator tests again
# with every cluster walking, and with the lists left to buildPairLists.
foreach(source walk off)
  add_test(NAME core.search-lists-${source} COMMAND sphx_core_tests --gtest_filter=Estimators.*:Limits.*:Stability.*)
  set_tests_properties(core.search-lists-${source} PROPERTIES LABELS "core" ENVIRONMENT "SPHX_SEARCH_LISTS=${source}")
endforeach()

# The command line end to end: it runs the real sphx binary.
add_executable(sphx_cli_tests
  cli/test_csv.cpp
  cli/test_cli.cpp
)
target_include_directories(sphx_cli_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sphx_cli_tests PRIVATE sphx_cli_lib GTest::gtest_main)
target_compile_definitions(sphx_cli_tests PRIVATE SPHX_CLI_PATH="$<TARGET_FILE:sphx>")
add_dependencies(sphx_cli_tests sphx)
sphx_set_warnings(sphx_cli_tests)
gtest_discover_tests(sphx_cli_tests PROPERTIES LABELS "cli" DISCOVERY_TIMEOUT 60)

# `sphx render` end to end, with and without a display (label "render").
add_executable(sphx_render_cli_tests cli/test_render_cli.cpp cli/test_reproduce_cli.cpp
  scenes/test_kernel_comparison_cli.cpp)
target_include_directories(sphx_render_cli_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cli)
target_link_libraries(sphx_render_cli_tests PRIVATE sphx_scenes GTest::gtest_main)
target_compile_definitions(sphx_render_cli_tests PRIVATE SPHX_CLI_PATH="$<TARGET_FILE:sphx>")
add_dependencies(sphx_render_cli_tests sphx)
sphx_set_warnings(sphx_render_cli_tests)
gtest_discover_tests(sphx_render_cli_tests PROPERTIES LABELS "render" DISCOVERY_TIMEOUT 60)

# The scene layer without a display: what each scene computes, that figures draw the study's numbers,
# presets and the image comparison.
add_executable(sphx_scene_tests scenes/test_scenes.cpp scenes/test_kernel_comparison.cpp)
target_link_libraries(sphx_scene_tests PRIVATE sphx_scenes GTest::gtest_main)
sphx_set_warnings(sphx_scene_tests)
gtest_discover_tests(sphx_scene_tests PROPERTIES LABELS "scenes" DISCOVERY_TIMEOUT 60)

# Image regression (label "render", needs an X server or Xvfb): every paper preset and every scene case
# rendered at 1200×800 and compared with tests/scenes/baselines/<name>.png. Outputs of failed tests are
# kept in <build>/image-tests/.
add_executable(sphx_image_check scenes/image_check.cpp)
target_link_libraries(sphx_image_check PRIVATE sphx_scenes)
sphx_set_warnings(sphx_image_check)
function(sphx_add_image_test name preset)
  add_test(NAME render.${name}
           COMMAND sphx_image_check ${name} ${preset} ${CMAKE_CURRENT_SOURCE_DIR}/scenes/baselines
                   ${PROJECT_BINARY_DIR}/image-tests)
  set_tests_properties(render.${name} PROPERTIES LABELS "render" TIMEOUT 300)
endfunction()
foreach(i RANGE 1 13)
  sphx_add_image_test(fig${i} fig${i})
endforeach()
file(GLOB sphx_scene_cases CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scenes/cases/*.json)
foreach(case ${sphx_scene_cases})
  get_filename_component(case_name ${case} NAME_WE)
  sphx_add_image_test(${case_name} ${case})
endforeach()

# The explorer under Qt Test (label "gui", needs X: scripts/test runs it under xvfb-run).
add_executable(sphx_gui_tests gui/test_gui.cpp)
set_target_properties(sphx_gui_tests PROPERTIES AUTOMOC ON)
target_link_libraries(sphx_gui_tests PRIVATE sphx_gui_lib Qt6::Test)
sphx_set_warnings(sphx_gui_tests)
add_test(NAME gui.explorer COMMAND sphx_gui_tests)
set_tests_properties(gui.explorer PROPERTIES LABELS "gui" TIMEOUT 600 ENVIRONMENT "QT_QPA_PLATFORM=xcb")
# The same frame at a device-pixel ratio of 2 (a 4K screen): fonts and lines scale once, not twice.
add_test(NAME gui.explorer.hidpi COMMAND sphx_gui_tests viewFramebufferMatchesTheOffscreenRender)
set_tests_properties(gui.explorer.hidpi PROPERTIES LABELS "gui" TIMEOUT 300
                     ENVIRONMENT "QT_QPA_PLATFORM=xcb;QT_SCALE_FACTOR=2")

# sphx-gui reads --session itself: Qt's session management would otherwise take "--session ID" out of
# argv before the parser sees it, and the explorer would silently open fig. 3.
add_test(NAME gui.session-option
         COMMAND sphx-gui --session ${CMAKE_CURRENT_BINARY_DIR}/no-such-session.json
                 --screenshot ${CMAKE_CURRENT_BINARY_DIR}/no-such-session.png)
set_tests_properties(gui.session-option PROPERTIES LABELS "gui" TIMEOUT 120 ENVIRONMENT "QT_QPA_PLATFORM=xcb"
                     PASS_REGULAR_EXPRESSION "no-such-session.json cannot be read")

# sphx study (issue 16): 1 and 2 MPI ranks give the same bytes, kill and --resume, bad configs, failing tasks.
add_test(NAME cli.study COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_study.sh $<TARGET_FILE:sphx> ${MPIEXEC_EXECUTABLE})
set_tests_properties(cli.study PROPERTIES LABELS "cli" TIMEOUT 600 ENVIRONMENT "OMP_NUM_THREADS=1")
# sphx sweep shared among ranks (issue 16): 1, 2 and 3 ranks write the same bytes.
add_test(NAME cli.shared-sweep
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_shared_sweep.sh $<TARGET_FILE:sphx> ${MPIEXEC_EXECUTABLE})
set_tests_properties(cli.shared-sweep PROPERTIES LABELS "cli" TIMEOUT 600 ENVIRONMENT "OMP_NUM_THREADS=1")

# Install and package (issue 17): the installed files alone, and the Debian package.
add_test(NAME install.prefix COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/test_install.sh ${CMAKE_BINARY_DIR})
add_test(NAME install.deb COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/test_deb.sh ${CMAKE_BINARY_DIR})
set_tests_properties(install.prefix install.deb PROPERTIES LABELS "install" TIMEOUT 300)
# Both run the install step of the whole build tree: one at a time.
set_tests_properties(install.prefix install.deb PROPERTIES RESOURCE_LOCK sphx_install)

# The Python module (issue 17): pytest on Debian's python3 against the built package and the built sphx.
if(SPHX_BUILD_PYTHON)
  add_test(NAME python.pytest
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python.pytest PROPERTIES LABELS "python" TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${SPHX_PYTHON_BUILD_DIR};SPHX_CLI=$<TARGET_FILE:sphx>;OMP_NUM_THREADS=2")
endif()
