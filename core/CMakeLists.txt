# sphx_core: physics and numbers only. Eigen, OpenMP and nanoflann; never Qt or VTK.
add_library(sphx_core
  src/plummer.cpp
  src/sampler.cpp
  src/neighbours.cpp
  src/smoothing.cpp
  src/estimators.cpp
  src/errors.cpp
  src/stats.cpp
  src/probes.cpp
  src/sweep_geometry.cpp
  src/sweep_density.cpp
  src/sweep_field.cpp
  src/sweep_optima.cpp
  src/study.cpp
  src/stability.cpp
  src/bias.cpp
  src/field_engine.cpp
  src/field_fixed_count.cpp
  src/huge_pages.cpp
)
add_library(sphx::core ALIAS sphx_core)
target_include_directories(sphx_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sphx_core
  PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX
  PRIVATE nanoflann::nanoflann Boost::headers)
sphx_set_warnings(sphx_core)
# errno from libm is never read; without it sqrt vectorises and needs no error branch.
target_compile_options(sphx_core PRIVATE -fno-math-errno)
# The sampler promises bit-identical particles on any compiler: no fused multiply-add contraction.
set_source_files_properties(src/sampler.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
# The density pass has AVX clones; without contraction every clone computes the same d² bits as the
# scalar neighbour lists and the oracle.
set_source_files_properties(src/sweep_density.cpp src/field_engine.cpp src/field_fixed_count.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
