# The `pyre` command. Each subcommand lives in its own cmd_*.cpp: `render` in the
# executable, which does not link OpenVDB; the others in the OpenVDB module
# pyre-openvdb.so beside it, loaded on first use (commands.hpp).
set(PYRE_CLI_SOURCES
  main.cpp
  cmd_render.cpp
  openvdb_module.cpp
)
set(PYRE_OPENVDB_COMMAND_SOURCES
  openvdb_module_entry.cpp
  cmd_bake.cpp
  cmd_simulate.cpp
  cmd_export.cpp
  cmd_validate.cpp
)
# The simulator (Nguyen02) as a library the tests and benchmarks link too.
set(PYRE_SIM_SOURCES
  sim/mac_grid.cpp
  sim/pressure_solver.cpp
  sim/ghost_fluid.cpp
  sim/level_set.cpp
  sim/advection.cpp
  sim/combustion.cpp
  sim/forces.cpp
  sim/sources.cpp
  sim/fire_solver.cpp
  sim/diagnostics.cpp
)
add_library(pyre_sim STATIC ${PYRE_SIM_SOURCES})
target_include_directories(pyre_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pyre_sim PUBLIC pyre_vdb OpenMP::OpenMP_CXX PRIVATE pyre_warnings)

# Scene files (TOML -> pyre::sim::Scene), with scenes/default.toml compiled in.
pyre_embed_text(${CMAKE_CURRENT_BINARY_DIR}/generated/default_scene.cpp default_scene_toml
                ${PROJECT_SOURCE_DIR}/scenes/default.toml)
add_library(pyre_scene STATIC sim/scene_file.cpp ${CMAKE_CURRENT_BINARY_DIR}/generated/default_scene.cpp)
target_include_directories(pyre_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pyre_scene PUBLIC pyre_core PRIVATE tomlplusplus::tomlplusplus fmt::fmt pyre_warnings)

add_library(pyre_cli_support STATIC progress.cpp frames.cpp image_io.cpp image_exr.cpp image_png.cpp
            blackbody_strip.cpp display_exposure.cpp)
target_include_directories(pyre_cli_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pyre_cli_support PUBLIC pyre_core PRIVATE OpenEXR::OpenEXR PNG::PNG OpenMP::OpenMP_CXX pyre_warnings)

# The procedural test fire (`pyre bake --procedural`, benchmarks).
add_library(pyre_procedural STATIC procedural_fire.cpp)
target_include_directories(pyre_procedural PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pyre_procedural PUBLIC pyre_vdb PRIVATE pyre_warnings)

# POV-Ray export and validation (`pyre export povray`, `pyre validate povray`).
add_library(pyre_povray STATIC povray/dense_volume.cpp povray/df3.cpp povray/pov_scene.cpp
            povray/povray_runner.cpp povray/image_compare.cpp povray/error_plot.cpp
            povray/validation.cpp povray/synthetic_volume.cpp)
target_include_directories(pyre_povray PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pyre_povray PUBLIC pyre_vdb PRIVATE pyre_cli_support PkgConfig::FreeType pyre_warnings)

# Frame output (baked emission, metadata) and checkpoints of `pyre simulate`.
add_library(pyre_simulate_io STATIC simulate_output.cpp checkpoint.cpp)
target_include_directories(pyre_simulate_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pyre_simulate_io PUBLIC pyre_vdb pyre_scene pyre_sim PRIVATE fmt::fmt ZLIB::ZLIB pyre_warnings)

add_executable(pyre ${PYRE_CLI_SOURCES})
target_link_libraries(pyre PRIVATE pyre_core pyre_cli_support CLI11::CLI11 fmt::fmt ${CMAKE_DL_LIBS}
                      pyre_warnings)

# Everything in the module is hidden but its entry point, pyre_openvdb_module().
add_library(pyre_openvdb_commands MODULE ${PYRE_OPENVDB_COMMAND_SOURCES})
target_link_libraries(pyre_openvdb_commands PRIVATE pyre_vdb pyre_scene pyre_sim pyre_simulate_io
                      pyre_cli_support pyre_povray pyre_procedural CLI11::CLI11
                      tomlplusplus::tomlplusplus fmt::fmt pyre_warnings)
set_target_properties(pyre_openvdb_commands PROPERTIES PREFIX "" OUTPUT_NAME pyre-openvdb
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
# Sanitizer builds leave the sanitizer and coverage runtimes to the executable.
target_link_options(pyre_openvdb_commands PRIVATE -Wl,--exclude-libs,ALL $<$<NOT:$<BOOL:${PYRE_SANITIZE}>>:-Wl,--no-undefined>)
# Building `pyre` builds its module.
add_dependencies(pyre pyre_openvdb_commands)
