# sphx_core: physics and numbers only. Eigen, OpenMP and nanoflann; never Qt or VTK.
add_library(sphx_core
  src/plummer.cpp
  src/sampler.cpp
  src/neighbours.cpp
  src/smoothing.cpp
  src/estimators.cpp
  src/kernel.cpp
  src/errors.cpp
  src/stats.cpp
  src/probes.cpp
  src/sweep_geometry.cpp
  src/sweep_density.cpp
  src/sweep_density_kernels.cpp
  src/sweep_field.cpp
  src/sweep_tail.cpp
  src/sweep_shared.cpp
  src/sweep_optima.cpp
  src/study.cpp
  src/rescaling.cpp
  src/cost.cpp
  src/progress.cpp
  src/stability.cpp
  src/bias.cpp
  src/bucket_tree.cpp
  src/field_engine.cpp
  src/field_smoothing.cpp
  src/huge_pages.cpp
  src/cluster_dispatch.cpp
  src/cluster_kernels_sse2.cpp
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
# sweep_field.cpp passes 8-wide vectors between always-inlined helpers of its target_clones functions;
# GCC warns of the 64-byte-vector ABI where it emits the clones (-Wpsabi), past the reach of a pragma.
# No such call crosses a translation unit or an ISA boundary.
set_source_files_properties(src/sweep_field.cpp PROPERTIES COMPILE_OPTIONS "-Wno-psabi")
# The density pass has AVX clones; without contraction every clone computes the same d² bits as the
# scalar neighbour lists and the oracle.
set_source_files_properties(src/sweep_density.cpp src/bucket_tree.cpp src/field_engine.cpp src/field_smoothing.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
# The cluster-pair kernels: one unit per instruction set, each with its own target flags, chosen at run
# time (cluster_dispatch.cpp; SPHX_ISA=avx512|avx2|sse2 forces one). SPHX_ISA_DISPATCH=OFF builds the
# baseline (SSE2) kernels alone. No contraction: d² must have the oracle's bits; the kernels fuse
# explicitly where they mean to.
option(SPHX_ISA_DISPATCH "build AVX-512 and AVX2 cluster kernels besides the baseline ones" ON)
set_source_files_properties(src/cluster_kernels_sse2.cpp src/cluster_dispatch.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
if(SPHX_ISA_DISPATCH)
  target_sources(sphx_core PRIVATE src/cluster_kernels_avx512.cpp src/cluster_kernels_avx2.cpp)
  set_source_files_properties(src/cluster_kernels_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f;-mfma;-mavx2;-ffp-contract=off")
  set_source_files_properties(src/cluster_kernels_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-ffp-contract=off")
  set_source_files_properties(src/cluster_dispatch.cpp PROPERTIES COMPILE_DEFINITIONS "SPHX_HAVE_AVX512;SPHX_HAVE_AVX2")
endif()
