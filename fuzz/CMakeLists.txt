# libFuzzer harnesses (AEROM_FUZZ=ON, clang; scripts/fuzz.sh builds and runs them): the URDF
# loader, the case-file parser, TRAJ.json and the states CSV. The whole build carries
# -fsanitize=fuzzer-no-link,address,undefined (set by scripts/sanitizer-build.sh); the harnesses
# link libFuzzer.
function(aerom_fuzzer name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address)
  target_link_libraries(${name} PRIVATE aerom::planning)
  target_compile_definitions(${name} PRIVATE AEROM_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
endfunction()
aerom_fuzzer(fuzz_urdf)
aerom_fuzzer(fuzz_case_file)
aerom_fuzzer(fuzz_trajectory)
aerom_fuzzer(fuzz_states_csv ${PROJECT_SOURCE_DIR}/apps/aerom/io.cpp)
