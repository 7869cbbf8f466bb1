# Google Benchmark suite for the kernels and estimator loops (not run by ctest: benchmarks are not tests).
find_package(benchmark REQUIRED)
add_executable(sphx_bench_kernels bench_kernels.cpp)
target_link_libraries(sphx_bench_kernels PRIVATE sphx_core benchmark::benchmark)
sphx_set_warnings(sphx_bench_kernels)
# As in the core: the square-root loop vectorises only without errno.
target_compile_options(sphx_bench_kernels PRIVATE -fno-math-errno)
# BM_FmaLanes measures fused multiply-adds: a * m + c must contract to one (ISO C++ mode turns that off).
set_source_files_properties(bench_kernels.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=fast")

# The computation behind each slider of the explorer (display-free).
add_executable(sphx_bench_scenes bench_scenes.cpp)
target_link_libraries(sphx_bench_scenes PRIVATE sphx_scenes benchmark::benchmark)
sphx_set_warnings(sphx_bench_scenes)

# The sweep from scratch per kernel, stage by stage.
add_executable(sphx_bench_sweep bench_sweep.cpp)
target_link_libraries(sphx_bench_sweep PRIVATE sphx_core benchmark::benchmark)
sphx_set_warnings(sphx_bench_sweep)
