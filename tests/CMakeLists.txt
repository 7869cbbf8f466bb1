find_package(GTest REQUIRED)
include(GoogleTest)

# Display-free tests of the core: physics against analytic values, limits and a brute-force oracle.
add_executable(sphx_core_tests
  oracle/brute_force.cpp
  core/test_kernel.cpp
  core/test_plummer.cpp
  core/test_sampler.cpp
  core/test_errors.cpp
  core/test_estimators.cpp
  core/test_limits.cpp
  core/test_stats.cpp
  core/test_sweep.cpp
  core/test_probes.cpp
)
target_include_directories(sphx_core_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sphx_core_tests PRIVATE sphx_core GTest::gtest_main)
sphx_set_warnings(sphx_core_tests)
gtest_discover_tests(sphx_core_tests PROPERTIES LABELS "core" DISCOVERY_TIMEOUT 60)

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
