cmake_minimum_required(VERSION 3.25)
# C is enabled because VTK 9.1's CMake package needs MPI_C (see shared/design/PLATFORM.md).
project(sphx VERSION 0.1.0 DESCRIPTION "SPH pressure-force error explorer" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SPHX_WERROR "Treat compiler warnings as errors" OFF)
option(SPHX_BUILD_TESTS "Build the test suite" ON)
option(SPHX_BUILD_BENCH "Build the Google Benchmark suite" ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(SphxWarnings)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(CLI11 REQUIRED)
find_package(nanoflann REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(X11 REQUIRED)
# VTK 9.1's package refers to MPI::MPI_C, so MPI (C) must be found first (shared/design/PLATFORM.md).
find_package(MPI REQUIRED COMPONENTS C)
find_package(VTK 9.1 REQUIRED COMPONENTS
  CommonCore CommonDataModel ChartsCore RenderingContext2D RenderingContextOpenGL2 RenderingCore
  RenderingFreeType RenderingOpenGL2 InteractionStyle IOImage)
find_package(Qt6 6.4 REQUIRED COMPONENTS Widgets OpenGL OpenGLWidgets Concurrent Charts Test)

add_subdirectory(core)
add_subdirectory(app)

if(SPHX_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SPHX_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# The Debian package (cpack -G DEB in the build tree). Its library dependencies come from
# dpkg-shlibdeps; the others are the lines of scripts/debian-packages.txt marked "runtime".
file(STRINGS ${PROJECT_SOURCE_DIR}/scripts/debian-packages.txt SPHX_PACKAGE_LINES REGEX "#[ ]*runtime")
set(SPHX_RUNTIME_PACKAGES "")
foreach(line IN LISTS SPHX_PACKAGE_LINES)
  string(REGEX REPLACE "[ \t]*#.*" "" pkg "${line}")
  list(APPEND SPHX_RUNTIME_PACKAGES "${pkg}")
endforeach()
list(JOIN SPHX_RUNTIME_PACKAGES ", " SPHX_RUNTIME_DEPENDS)
set(CPACK_PACKAGE_NAME sphx)
set(CPACK_PACKAGE_VENDOR "sphx")
set(CPACK_PACKAGE_CONTACT "sphx developers <sphx@invalid>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "How well SPH approximates the pressure force, and how to choose h")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "${SPHX_RUNTIME_DEPENDS}")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
include(CPack)
