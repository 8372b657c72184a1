# Benchmarks: built with the project, run by scripts/bench.sh (see README.md).
add_executable(bench_povray bench_povray.cpp)
target_link_libraries(bench_povray PRIVATE pyre_povray pyre_openvdb pyre_warnings)
target_compile_definitions(bench_povray PRIVATE PYRE_BINARY="$<TARGET_FILE:pyre>")
add_dependencies(bench_povray pyre)
add_executable(bench_simulate bench_simulate.cpp)
target_link_libraries(bench_simulate PRIVATE pyre_sim pyre_scene pyre_simulate_io pyre_warnings)
add_executable(bench_bake bench_bake.cpp)
target_link_libraries(bench_bake PRIVATE pyre_bake TBB::tbb pyre_warnings)
add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE pyre_render pyre_bake pyre_cli_support pyre_procedural pyre_warnings)
# NanoVDB's sampler against a dense array (scripts/bench.sh nanovdb), when the headers
# are there (libnanovdb-dev: scripts/install-deps.sh --bench).
find_path(NANOVDB_INCLUDE_DIR nanovdb/NanoVDB.h)
if(NANOVDB_INCLUDE_DIR)
  add_executable(bench_nanovdb bench_nanovdb_sampling.cpp)
  target_include_directories(bench_nanovdb SYSTEM PRIVATE ${NANOVDB_INCLUDE_DIR})
  target_link_libraries(bench_nanovdb PRIVATE pyre_medium pyre_private_headers OpenMP::OpenMP_CXX Threads::Threads)
endif()

# `ctest -L bench` runs every benchmark through scripts/bench.sh, one at a time (they
# time themselves against their peers). They are not tests: scripts/pyre.sh test and CI
# leave them out (-LE bench).
foreach(benchmark povray simulate bake render figures)
  add_test(NAME bench_${benchmark} COMMAND ${PROJECT_SOURCE_DIR}/scripts/bench.sh ${benchmark})
  set_tests_properties(bench_${benchmark} PROPERTIES LABELS bench RUN_SERIAL TRUE TIMEOUT 0
                       ENVIRONMENT "BUILD_DIR=${CMAKE_BINARY_DIR}")
endforeach()
