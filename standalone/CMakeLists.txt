# The `pyre` command. Each subcommand lives in its own cmd_*.cpp.
set(PYRE_CLI_SOURCES
  main.cpp
  cmd_bake.cpp
  cmd_render.cpp
  cmd_simulate.cpp
  cmd_export.cpp
  cmd_validate.cpp
)
# The simulator (Nguyen02) as a library the tests and benchmarks link too.
set(PYRE_SIM_SOURCES
)

add_library(pyre_cli_support STATIC progress.cpp frames.cpp)
target_include_directories(pyre_cli_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pyre_cli_support PUBLIC pyre_core PRIVATE pyre_warnings)

add_executable(pyre ${PYRE_CLI_SOURCES})
target_link_libraries(pyre PRIVATE pyre_core pyre_cli_support CLI11::CLI11 tomlplusplus::tomlplusplus
                      fmt::fmt pyre_warnings)
