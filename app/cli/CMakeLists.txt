# The pieces of the command line that tests use directly (CSV, atomic output, option parsing, commands).
add_library(sphx_cli_lib STATIC
  csv.cpp
  atomic_output.cpp
  options.cpp
  optima_csv.cpp
  cmd_study.cpp
  mpi_session.cpp
  study_report.cpp
  cmd_sample.cpp
  cmd_field.cpp
  cmd_summary.cpp
  cmd_sweep.cpp
  cmd_bench.cpp
  cmd_render.cpp
  cmd_reproduce.cpp
  reproduce_claims.cpp
  reproduce_kernels.cpp
  report.cpp
  progress.cpp
  app.cpp
)
target_include_directories(sphx_cli_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sphx_cli_lib PUBLIC sphx_core sphx_scenes CLI11::CLI11 MPI::MPI_C)
target_compile_definitions(sphx_cli_lib PUBLIC SPHX_VERSION="${PROJECT_VERSION}")
sphx_set_warnings(sphx_cli_lib)

add_executable(sphx main.cpp)
target_link_libraries(sphx PRIVATE sphx_cli_lib)
sphx_set_warnings(sphx)

# sphx(1), generated at build time from the same CLI11 definitions as --help.
add_executable(sphx-manpage manpage.cpp)
target_link_libraries(sphx-manpage PRIVATE sphx_cli_lib)
sphx_set_warnings(sphx-manpage)
set(SPHX_MAN_PAGE ${CMAKE_BINARY_DIR}/man/sphx.1)
add_custom_command(OUTPUT ${SPHX_MAN_PAGE}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/man
  COMMAND sphx-manpage ${SPHX_MAN_PAGE}
  DEPENDS sphx-manpage
  COMMENT "Generating sphx(1) from the command-line definitions")
add_custom_target(sphx-man ALL DEPENDS ${SPHX_MAN_PAGE})

install(TARGETS sphx RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${SPHX_MAN_PAGE} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
