# libFuzzer harnesses (PYRE_FUZZ=ON, clang; scripts/sanitize.sh builds them with ASan and
# UBSan): pyre's VDB decoder, the scene parser, the checkpoint reader and the OCIO
# config path. CTest label `fuzz` (with `external`) runs each for PYRE_FUZZ_SECONDS (30 s by default);
# scripts/fuzz.sh runs them for as long as asked.
set(PYRE_FUZZ_SECONDS 30 CACHE STRING "Seconds each fuzz harness runs under CTest")

add_executable(fuzz_seeds fuzz_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE OpenVDB::openvdb)

function(pyre_add_fuzzer name)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(fuzz_${name} PRIVATE pyre_private_headers)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  add_test(NAME fuzz_${name}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh $<TARGET_FILE:fuzz_${name}> ${name}
                   ${PYRE_FUZZ_SECONDS} $<TARGET_FILE:fuzz_seeds> $<TARGET_FILE:pyre> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/work_${name})
  set_tests_properties(fuzz_${name} PROPERTIES LABELS "external;fuzz" TIMEOUT 600)
endfunction()

pyre_add_fuzzer(vdb_decoder pyre_io)
pyre_add_fuzzer(scene_parser pyre_scene)
pyre_add_fuzzer(checkpoint pyre_simulate_io ZLIB::ZLIB)
pyre_add_fuzzer(ocio_config pyre_colour)
