# The render-stage module: one static library per folder of src/, layered so that
# dependencies point one way (docs/architecture.md):
#
#   pyre_plugin (abi/) ─► pyre_render (render/) ─► pyre_medium (medium/) ─► pyre_colour (colour/)
#        │                                               │                       │
#        └─► pyre_openvdb (openvdb/) ◄─ pyre_bake (bake/) └─► pyre_io (io/) ─────┴─► pyre_core (core/)
#
# Public headers are in include/pyre/<folder>/, one folder per library; private headers
# in src/<folder>/, included as "<folder>/name.hpp". Only pyre_openvdb and pyre_bake
# link OpenVDB.

set(PYRE_GENERATED_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
pyre_embed_text(${PYRE_GENERATED_DIR}/cie1931_2deg_cmf.cpp cie1931_2deg_cmf_csv
                ${CMAKE_CURRENT_SOURCE_DIR}/data/cie1931_2deg_cmf.csv)
pyre_embed_text(${PYRE_GENERATED_DIR}/default_ocio_config.cpp default_ocio_config
                ${PROJECT_SOURCE_DIR}/ocio/config.ocio)
configure_file(src/core/version.cpp.in ${PYRE_GENERATED_DIR}/version.cpp @ONLY)

# The private headers of src/, for the libraries of this folder (and white-box tests).
add_library(pyre_private_headers INTERFACE)
target_include_directories(pyre_private_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)

# pyre_library(NAME SOURCES... [PUBLIC libs...] [PRIVATE libs...])
function(pyre_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC} PRIVATE pyre_private_headers pyre_warnings ${ARG_PRIVATE})
endfunction()

# Errors, the atomic writer, page memory, rays and boxes, the version.
pyre_library(pyre_core
  SOURCES src/core/output_file.cpp src/core/page_memory.cpp src/core/ray.cpp src/core/memory_limit.cpp
          ${PYRE_GENERATED_DIR}/version.cpp
  PUBLIC OpenMP::OpenMP_CXX)

# Colour science: Planck, the CIE observer, temperature tables, chemiluminescence, the
# OCIO pipeline and the Kirchhoff kernel.
pyre_library(pyre_colour
  SOURCES src/colour/spectrum.cpp src/colour/chemiluminescence.cpp src/colour/colour.cpp
          src/colour/temperature_table.cpp src/colour/colour_pipeline.cpp
          ${PYRE_GENERATED_DIR}/cie1931_2deg_cmf.cpp ${PYRE_GENERATED_DIR}/default_ocio_config.cpp
  PUBLIC pyre_core
  PRIVATE PkgConfig::OpenColorIO)

# pyre's own VDB decoder (no OpenVDB): probe, tree decoder, zip and blosc chunks.
pyre_library(pyre_io
  SOURCES src/io/vdb_probe.cpp src/io/vdb_decoder.cpp src/io/vdb_tree.cpp
  PUBLIC pyre_core
  PRIVATE ZLIB::ZLIB PkgConfig::Blosc)

# The participating medium: GridMedium, its sources (pyre's decoder) and brick map.
pyre_library(pyre_medium
  SOURCES src/medium/grid_medium.cpp src/medium/lattice_fill.cpp src/medium/lattice_resample.cpp
          src/medium/medium_source.cpp
          src/medium/medium_source_native.cpp src/medium/sparse_lattice.cpp src/medium/sparse_load.cpp
          src/medium/channel_fill.cpp
  PUBLIC pyre_colour
  PRIVATE pyre_io)

# The camera, the marcher of Nilsson & Kinner 2013, walls, and whole images.
pyre_library(pyre_render
  SOURCES src/render/camera.cpp src/render/marcher.cpp src/render/walls.cpp src/render/render.cpp
  PUBLIC pyre_medium)

# Reading and writing through OpenVDB: grid I/O and the medium from OpenVDB grids (any
# linear axis-aligned transforms).
pyre_library(pyre_openvdb
  SOURCES src/openvdb/grid_io.cpp src/openvdb/decoded_grids.cpp src/openvdb/medium_source_openvdb.cpp
  PUBLIC pyre_medium OpenVDB::openvdb
  PRIVATE pyre_io)

# The emission baker: temperature (and σa) to colour-managed emission grids.
pyre_library(pyre_bake
  SOURCES src/bake/emission_baker.cpp src/bake/reaction_sheet.cpp
  PUBLIC pyre_colour pyre_openvdb)

# The render-stage plugin: a shared library whose only exported symbol is
# pyre_plugin_api() (include/pyre/pyre.h); everything else, the static C++ core
# included, is hidden. It reads VDB files through pyre's own decoder alone: it does
# not link OpenVDB (tested with readelf).
add_library(pyre_plugin SHARED src/abi/plugin_abi.cpp)
target_link_libraries(pyre_plugin PRIVATE pyre_render pyre_warnings)
set_target_properties(pyre_plugin PROPERTIES OUTPUT_NAME pyre C_VISIBILITY_PRESET hidden
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_options(pyre_plugin PRIVATE -Wl,--exclude-libs,ALL
                    -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/src/abi/pyre_plugin.map)
set_target_properties(pyre_plugin PROPERTIES LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/abi/pyre_plugin.map)
