include(Catch)

# pyre_add_test(NAME LABELS labels... SOURCES... [LIBS ...]): one Catch2 executable, its
# cases registered with CTest under LABELS: `unit` (in-process), `cli` (runs the pyre
# command), `external` plus the tool's own label (`povray`, `ociocheck`), for cases
# that need a program from outside pyre, and `slow` for measurements of minutes. A case whose tool is missing exits 77
# (external_tool.hpp), which CTest counts as skipped; .ci/run fails on any skip.
# SLOW_CASES regex: cases of the executable whose names match get the label `slow` too.
# RSS_CASES regex: cases that measure or limit pyre's own memory get the label `rss`
# too (the sanitizer build leaves them out: its shadow memory is not pyre's, and it
# cannot start under an address-space limit).
function(pyre_add_test name)
  cmake_parse_arguments(ARG "" "SLOW_CASES;RSS_CASES" "LABELS;SOURCES;LIBS" ${ARGN})
  if(NOT ARG_LABELS)
    message(FATAL_ERROR "pyre_add_test(${name}): LABELS is required (unit, cli or external + tool)")
  endif()
  # CTest splits a discovered test's name at ';' and then runs no test case at all
  # (Catch2: "No test cases matched"), which passes: refuse such names here.
  foreach(source IN LISTS ARG_SOURCES)
    file(STRINGS ${source} bad REGEX "TEST_CASE\\(\"[^\"]*;")
    if(bad)
      message(FATAL_ERROR "${source}: a TEST_CASE name contains ';' (CTest would split it and run nothing)")
    endif()
    # A name that starts with '-' reaches Catch2 as an option, not a filter: it fails.
    file(STRINGS ${source} bad REGEX "TEST_CASE\\(\"-")
    if(bad)
      message(FATAL_ERROR "${source}: a TEST_CASE name starts with '-' (Catch2 would read it as an option)")
    endif()
  endforeach()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE Catch2::Catch2 pyre_bake pyre_render pyre_warnings ${ARG_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    PYRE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    PYRE_BINARY="$<TARGET_FILE:pyre>")
  add_dependencies(${name} pyre)
  catch_discover_tests(${name} TEST_LIST ${name}_TESTS
                       PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2" SKIP_RETURN_CODE 77)
  # Catch's PROPERTIES cannot carry a list value (it is flattened into one command
  # line), so the labels are set by a CTest include file read after the discovered list.
  set(labels_file "${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake")
  set(slow_cases "")
  foreach(extra IN ITEMS slow rss)
    string(TOUPPER "${extra}" upper)
    if(ARG_${upper}_CASES)
      string(CONCAT slow_cases "${slow_cases}" "  foreach(t IN LISTS ${name}_TESTS)\n"
                     "    if(t MATCHES \"${ARG_${upper}_CASES}\")\n"
                     "      set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${ARG_LABELS};${extra}\")\n"
                     "    endif()\n  endforeach()\n")
    endif()
  endforeach()
  file(WRITE "${labels_file}"
       "if(${name}_TESTS)\n  set_tests_properties(\${${name}_TESTS} PROPERTIES LABELS \"${ARG_LABELS}\")\n"
       "${slow_cases}" "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${labels_file}")
endfunction()

add_library(pyre_test_main OBJECT support/test_main.cpp)
target_link_libraries(pyre_test_main PRIVATE Catch2::Catch2)

pyre_add_test(test_infrastructure LABELS unit SOURCES cli_support/test_frames.cpp openvdb/test_grid_io.cpp core/test_output_file.cpp
              LIBS pyre_test_main pyre_cli_support)
target_link_libraries(test_infrastructure PRIVATE pyre_private_headers)
pyre_add_test(test_scene_file LABELS unit SOURCES scene/test_scene_file.cpp LIBS pyre_test_main pyre_scene)
pyre_add_test(test_colour LABELS unit SOURCES colour/test_colour.cpp colour/test_colour_pipeline.cpp colour/test_colour_image.cpp
              cli_support/test_display_view.cpp
              LIBS pyre_test_main pyre_cli_support PkgConfig::OpenImageIO OpenEXR::OpenEXR)
pyre_add_test(test_bake LABELS unit SOURCES bake/test_bake.cpp LIBS pyre_test_main)
pyre_add_test(test_bake_cli LABELS cli RSS_CASES "address-space limit" SOURCES cli/test_bake_cli.cpp cli/test_bake_mutants.cpp cli/test_bad_values_cli.cpp
              cli/test_full_disk_cli.cpp
              LIBS pyre_test_main)
pyre_add_test(test_vdb_decoder LABELS unit SOURCES io/test_vdb_decoder.cpp io/test_vdb_decoder_layout.cpp LIBS pyre_test_main)
target_link_libraries(test_vdb_decoder PRIVATE pyre_private_headers pyre_io)
pyre_add_test(test_render LABELS unit SOURCES render/test_render_marcher.cpp render/test_march_kernel.cpp render/test_render_geometry.cpp render/test_render_walls.cpp
              render/test_render_spectral.cpp render/test_render_room.cpp medium/test_grid_loading.cpp medium/test_medium_readers.cpp
              medium/test_lattice_fill.cpp medium/test_medium_transforms.cpp medium/test_sparse_medium.cpp
              LIBS pyre_test_main pyre_private_headers)
pyre_add_test(test_povray LABELS external povray
              SOURCES validation/test_povray_export.cpp validation/test_povray_validate.cpp validation/test_povray_exr.cpp
              validation/test_povray_farm.cpp
              LIBS pyre_test_main pyre_povray pyre_cli_support PkgConfig::OpenImageIO)
pyre_add_test(test_ociocheck LABELS external ociocheck SOURCES colour/test_ociocheck.cpp LIBS pyre_test_main)
# Files baked with one OCIO config rendered with Blender 3.4's (Debian's `blender`).
pyre_add_test(test_colour_configs LABELS external blender SOURCES colour/test_colour_configs.cpp
              LIBS pyre_test_main PkgConfig::OpenImageIO)
# Blender 3.4 (Debian's `blender`) with the add-on in plugin/blender: Cycles against pyre
# render. Slow (a simulation and Blender's start-up), so the sanitizer build leaves it out.
pyre_add_test(test_blender LABELS external blender SLOW_CASES "blender" SOURCES blender/test_blender_cycles.cpp
              LIBS pyre_test_main)
target_compile_definitions(test_blender PRIVATE PYRE_PLUGIN_PATH="$<TARGET_FILE:pyre_plugin>")
add_dependencies(test_blender pyre_plugin)
# Farm-safe bake and render: chunks, skips, failures (README "On a farm").
pyre_add_test(test_farm_cli LABELS cli SOURCES cli/test_farm_cli.cpp LIBS pyre_test_main pyre_cli_support)
pyre_add_test(test_slurm_chain LABELS unit SOURCES farm/test_slurm_chain.cpp LIBS pyre_test_main pyre_farm)
# `pyre farm slurm` on a one-node Slurm cluster the test starts on loopback
# (farm/local_slurm.sh; slurm-wlm and munge, as root). One at a time: it owns the node.
pyre_add_test(test_slurm_farm LABELS external slurm SOURCES farm/test_slurm_farm.cpp
              LIBS pyre_test_main pyre_cli_support)
set(labels_file "${CMAKE_CURRENT_BINARY_DIR}/test_slurm_farm_serial.cmake")
file(WRITE "${labels_file}" "if(test_slurm_farm_TESTS)\n  set_tests_properties(\${test_slurm_farm_TESTS} PROPERTIES RUN_SERIAL TRUE TIMEOUT 300)\nendif()\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${labels_file}")
pyre_add_test(test_simulate_cli LABELS cli SOURCES cli/test_simulate_cli.cpp
              LIBS pyre_test_main pyre_simulate_io pyre_cli_support ZLIB::ZLIB)
# Peak-RSS measurements (label rss: the sanitizer build leaves them out, its shadow
# memory and redzones are not pyre's).
pyre_add_test(test_memory_cli LABELS cli rss SOURCES cli/test_memory_cli.cpp LIBS pyre_test_main pyre_simulate_io)
# The default scene to frame 24, baked and rendered: the smooth base's measurements.
pyre_add_test(test_simulate_base LABELS cli slow SOURCES cli/test_simulate_base.cpp
              LIBS pyre_test_main pyre_simulate_io pyre_cli_support)

# A renderer host that knows pyre only through pyre.h and dlopen().
add_executable(host_dlopen abi/host_dlopen.c)
target_include_directories(host_dlopen PRIVATE ${PROJECT_SOURCE_DIR}/plugin/include)
target_link_libraries(host_dlopen PRIVATE ${CMAKE_DL_LIBS} m OpenMP::OpenMP_C)
if(PYRE_SANITIZE)
  # The plugin it loads is C++ with UBSan's vptr checks: link the host with the C++
  # driver so that the sanitizer's C++ runtime is in the process.
  set_target_properties(host_dlopen PROPERTIES LINKER_LANGUAGE CXX)
endif()
pyre_add_test(test_render_abi LABELS unit SOURCES abi/test_render_abi.cpp LIBS pyre_test_main ${CMAKE_DL_LIBS})
add_dependencies(test_render_abi host_dlopen pyre_plugin)
target_compile_definitions(test_render_abi PRIVATE PYRE_HOST_BINARY="$<TARGET_FILE:host_dlopen>"
                           PYRE_PLUGIN_PATH="$<TARGET_FILE:pyre_plugin>")
pyre_add_test(test_render_cli LABELS cli SOURCES cli/test_render_cli.cpp LIBS pyre_test_main pyre_cli_support OpenEXR::OpenEXR
              PkgConfig::OpenImageIO)
pyre_add_test(test_sim LABELS unit SOURCES sim/test_sim_advection.cpp sim/test_sim_projection.cpp sim/test_sim_level_set.cpp sim/test_sim_fire.cpp sim/test_sim_mixing.cpp sim/test_sim_core_shape.cpp
              LIBS pyre_test_main pyre_sim pyre_simulate_io)
# Nguyen02's front relations measured on planar fronts and nozzles: minutes each, so
# also labelled `slow` (the sanitizer build leaves them out: the short simulator tests
# run the same solver code under it).
pyre_add_test(test_sim_relations LABELS unit slow SOURCES sim/test_sim_front.cpp sim/test_sim_nozzle.cpp
              LIBS pyre_test_main pyre_sim pyre_simulate_io)
pyre_add_test(test_blue_core LABELS cli SLOW_CASES "flame base renders blue" SOURCES cli/test_blue_core.cpp
              LIBS pyre_test_main pyre_cli_support PkgConfig::OpenImageIO OpenEXR::OpenEXR)
