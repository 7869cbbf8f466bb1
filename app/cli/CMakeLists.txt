# The pieces of the command line that tests use directly (CSV, atomic output, option parsing, commands).
add_library(sphx_cli_lib STATIC
  csv.cpp
  atomic_output.cpp
  options.cpp
  cmd_sample.cpp
  cmd_field.cpp
  cmd_summary.cpp
  cmd_sweep.cpp
  cmd_bench.cpp
  cmd_render.cpp
  cmd_reproduce.cpp
  reproduce_claims.cpp
  report.cpp
  progress.cpp
)
target_include_directories(sphx_cli_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sphx_cli_lib PUBLIC sphx_core sphx_scenes CLI11::CLI11)
sphx_set_warnings(sphx_cli_lib)

add_executable(sphx main.cpp)
target_link_libraries(sphx PRIVATE sphx_cli_lib)
sphx_set_warnings(sphx)
