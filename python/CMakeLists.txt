# The Python module `sphx` (pybind11): the core's sample, field, sweep and Study on NumPy arrays.
# It is built against Debian's python3 (/usr/bin/python3, whose python3-numpy and python3-pytest the
# package list installs), not whichever python3 comes first on PATH.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the Python the module is built for")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 REQUIRED CONFIG)

# The package as it is imported: build/…/python/sphx/{__init__.py,_core.*.so}; PYTHONPATH=build/…/python.
set(SPHX_PYTHON_BUILD_DIR ${CMAKE_BINARY_DIR}/python CACHE INTERNAL "")
pybind11_add_module(sphx_python MODULE sphx_module.cpp)
set_target_properties(sphx_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${SPHX_PYTHON_BUILD_DIR}/sphx)
target_link_libraries(sphx_python PRIVATE sphx_core)
target_compile_definitions(sphx_python PRIVATE SPHX_VERSION="${PROJECT_VERSION}")
sphx_set_warnings(sphx_python)
# The core is linked into a shared object.
set_target_properties(sphx_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_custom_command(OUTPUT ${SPHX_PYTHON_BUILD_DIR}/sphx/__init__.py
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/sphx/__init__.py ${SPHX_PYTHON_BUILD_DIR}/sphx/__init__.py
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sphx/__init__.py
  COMMENT "Copying the sphx Python package")
add_custom_target(sphx_python_package ALL DEPENDS ${SPHX_PYTHON_BUILD_DIR}/sphx/__init__.py)
add_dependencies(sphx_python sphx_python_package)

# Debian's python3 looks in /usr/lib/python3.X/dist-packages and /usr/local/lib/python3.X/dist-packages,
# so one relative directory serves both the package (prefix /usr) and cmake --install (/usr/local).
set(SPHX_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
    CACHE STRING "where the sphx Python package is installed, relative to the prefix")
install(TARGETS sphx_python LIBRARY DESTINATION ${SPHX_PYTHON_INSTALL_DIR}/sphx)
install(FILES sphx/__init__.py DESTINATION ${SPHX_PYTHON_INSTALL_DIR}/sphx)
