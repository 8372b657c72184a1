# Benchmarks: built with the project, run by scripts/bench.sh (see README.md).
add_executable(bench_povray bench_povray.cpp)
target_link_libraries(bench_povray PRIVATE pyre_povray pyre_core pyre_warnings)
add_executable(bench_simulate bench_simulate.cpp)
target_link_libraries(bench_simulate PRIVATE pyre_sim pyre_scene pyre_core pyre_warnings)
add_executable(bench_bake bench_bake.cpp)
target_link_libraries(bench_bake PRIVATE pyre_core TBB::tbb pyre_warnings)
add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE pyre_core pyre_cli_support pyre_warnings)
