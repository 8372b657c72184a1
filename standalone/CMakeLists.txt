# The command line and the libraries it alone uses, one folder each (docs/architecture.md):
#   cli/            the `pyre` command and its OpenVDB module
#   cli_support/    frame patterns, progress, images (EXR, PNG), display exposure, emission spaces
#   simulate_io/    a simulated frame as OpenVDB grids, baked; checkpoints
#   validation/povray/  the POV-Ray reference
#   farm/           `pyre farm slurm`: job chain scripts, the first frame's estimate
#   procedural/     the procedural test fire
#   scene/          scene files (TOML) <-> sim::Scene
#   sim/            the simulator (no OpenVDB: dense frame fields out)
# Headers are included as "<folder>/name.hpp".
#
# The `pyre` command. Each subcommand lives in its own cli/cmd_*.cpp: `render` in the
# executable, which does not link OpenVDB; the others in the OpenVDB module
# pyre-openvdb.so beside it, loaded on first use (cli/commands.hpp).
set(PYRE_CLI_SOURCES
  cli/main.cpp
  cli/cmd_render.cpp
  cli/openvdb_module.cpp
)
set(PYRE_OPENVDB_COMMAND_SOURCES
  cli/openvdb_module_entry.cpp
  cli/cmd_bake.cpp
  cli/cmd_simulate.cpp
  cli/cmd_export.cpp
  cli/cmd_validate.cpp
  cli/cmd_farm.cpp
)
# The simulator (Nguyen02) as a library the tests and benchmarks link too.
set(PYRE_SIM_SOURCES
  sim/mac_grid.cpp
  sim/pressure_solver.cpp
  sim/ghost_fluid.cpp
  sim/level_set.cpp
  sim/advection.cpp
  sim/combustion.cpp
  sim/mixing.cpp
  sim/forces.cpp
  sim/sources.cpp
  sim/fire_solver.cpp
  sim/diagnostics.cpp
  sim/core_shape.cpp
)
add_library(pyre_sim STATIC ${PYRE_SIM_SOURCES})
target_include_directories(pyre_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pyre_sim PUBLIC pyre_core OpenMP::OpenMP_CXX PRIVATE pyre_warnings)

# Scene files (TOML -> pyre::sim::Scene), with scenes/default.toml compiled in.
pyre_embed_text(${CMAKE_CURRENT_BINARY_DIR}/generated/default_scene.cpp default_scene_toml
                ${PROJECT_SOURCE_DIR}/scenes/default.toml)
add_library(pyre_scene STATIC scene/scene_file.cpp ${CMAKE_CURRENT_BINARY_DIR}/generated/default_scene.cpp)
target_include_directories(pyre_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pyre_scene PUBLIC pyre_core PRIVATE tomlplusplus::tomlplusplus fmt::fmt pyre_warnings)

add_library(pyre_cli_support STATIC cli_support/progress.cpp cli_support/frames.cpp cli_support/image_io.cpp
            cli_support/image_exr.cpp cli_support/image_png.cpp cli_support/blackbody_strip.cpp
            cli_support/display_exposure.cpp cli_support/emission_space.cpp cli_support/farm_task.cpp)
target_include_directories(pyre_cli_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pyre_cli_support PUBLIC pyre_colour PRIVATE OpenEXR::OpenEXR PNG::PNG OpenMP::OpenMP_CXX fmt::fmt pyre_warnings)

# The procedural test fire (`pyre bake --procedural`, benchmarks).
add_library(pyre_procedural STATIC procedural/procedural_fire.cpp)
target_include_directories(pyre_procedural PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pyre_procedural PUBLIC pyre_openvdb PRIVATE pyre_warnings)

# POV-Ray export and validation (`pyre export povray`, `pyre validate povray`).
set(POVRAY validation/povray)
add_library(pyre_povray STATIC ${POVRAY}/dense_volume.cpp ${POVRAY}/df3.cpp ${POVRAY}/pov_scene.cpp
            ${POVRAY}/povray_runner.cpp ${POVRAY}/image_compare.cpp ${POVRAY}/error_plot.cpp
            ${POVRAY}/validation.cpp ${POVRAY}/synthetic_volume.cpp)
target_include_directories(pyre_povray PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pyre_povray PUBLIC pyre_render pyre_openvdb PRIVATE pyre_cli_support PkgConfig::FreeType pyre_warnings)

# Frame output (the frame's grids, baked emission, metadata) and checkpoints of `pyre simulate`.
add_library(pyre_simulate_io STATIC simulate_io/frame_grids.cpp simulate_io/simulate_output.cpp
            simulate_io/checkpoint.cpp)
target_include_directories(pyre_simulate_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pyre_simulate_io PUBLIC pyre_bake pyre_scene pyre_sim PRIVATE fmt::fmt ZLIB::ZLIB pyre_warnings)

# `pyre farm slurm`: the job chain's scripts and the first frame's estimate.
add_library(pyre_farm STATIC farm/slurm_chain.cpp farm/frame_estimate.cpp)
target_include_directories(pyre_farm PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pyre_farm PUBLIC pyre_core pyre_cli_support PRIVATE fmt::fmt pyre_warnings)

add_executable(pyre ${PYRE_CLI_SOURCES})
target_link_libraries(pyre PRIVATE pyre_render pyre_cli_support CLI11::CLI11 fmt::fmt ${CMAKE_DL_LIBS}
                      pyre_warnings)

# Everything in the module is hidden but its entry point, pyre_openvdb_module().
add_library(pyre_openvdb_commands MODULE ${PYRE_OPENVDB_COMMAND_SOURCES})
target_link_libraries(pyre_openvdb_commands PRIVATE pyre_bake pyre_render pyre_scene pyre_sim pyre_simulate_io
                      pyre_cli_support pyre_povray pyre_procedural pyre_farm CLI11::CLI11
                      tomlplusplus::tomlplusplus fmt::fmt pyre_warnings)
set_target_properties(pyre_openvdb_commands PROPERTIES PREFIX "" OUTPUT_NAME pyre-openvdb
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
# Sanitizer builds leave the sanitizer and coverage runtimes to the executable.
target_link_options(pyre_openvdb_commands PRIVATE -Wl,--exclude-libs,ALL $<$<NOT:$<BOOL:${PYRE_SANITIZE}>>:-Wl,--no-undefined>)
# Building `pyre` builds its module.
add_dependencies(pyre pyre_openvdb_commands)
