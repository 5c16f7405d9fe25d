# libFuzzer targets over what firl reads from outside: YAML configs, safetensors policy files,
# weights messages and MCAP recordings. Built with -DFIRL_BUILD_FUZZ=ON (clang; the top level adds
# the sanitizers and the coverage instrumentation to every firl library). Each target is a ctest
# test labelled `fuzz` that fuzzes for FIRL_FUZZ_SECONDS from a seed corpus written at build time
# by firl_fuzz_seeds with the project's own writers; any crash, hang, leak, out-of-memory or
# sanitizer report fails it. See README.md here.
set(FIRL_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz test (ctest -L fuzz) runs its fuzzer")

set(FIRL_FUZZ_DIR ${CMAKE_CURRENT_BINARY_DIR})
set(FIRL_FUZZ_SEEDS ${FIRL_FUZZ_DIR}/seeds)
add_custom_target(firl_fuzzers)

# The seed corpora: the shipped configs as they are, and files written by firl's own writers.
file(GLOB FIRL_FUZZ_CONFIG_SEEDS CONFIGURE_DEPENDS
     ${CMAKE_SOURCE_DIR}/launch/*.yaml
     ${CMAKE_SOURCE_DIR}/launch/scenarios/*.yaml
     ${CMAKE_SOURCE_DIR}/tests/integration/configs/*.yaml)
add_executable(firl_fuzz_seeds make_seeds.cpp)
target_link_libraries(firl_fuzz_seeds PRIVATE firl_config firl_policy firl_mcap firl_dds)
add_custom_command(
  OUTPUT ${FIRL_FUZZ_SEEDS}/stamp
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${FIRL_FUZZ_SEEDS}
  COMMAND firl_fuzz_seeds ${FIRL_FUZZ_SEEDS} ${FIRL_FUZZ_CONFIG_SEEDS}
  COMMAND ${CMAKE_COMMAND} -E touch ${FIRL_FUZZ_SEEDS}/stamp
  DEPENDS firl_fuzz_seeds ${FIRL_FUZZ_CONFIG_SEEDS}
  COMMENT "Writing the fuzz seed corpora")
add_custom_target(firl_fuzz_seed_corpora ALL DEPENDS ${FIRL_FUZZ_SEEDS}/stamp)
add_dependencies(firl_fuzzers firl_fuzz_seed_corpora)

# firl_fuzzer(NAME SEEDS dir LIBS ...): the fuzz target NAME.cpp and its ctest test NAME,
# which grows the corpus in <build>/fuzz/corpus/NAME from the seeds in <build>/fuzz/seeds/dir and
# leaves any crashing input in <build>/fuzz/artifacts/.
function(firl_fuzzer name)
  cmake_parse_arguments(F "" "SEEDS" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(firl_fuzzers ${name})
  file(MAKE_DIRECTORY ${FIRL_FUZZ_DIR}/corpus/${name} ${FIRL_FUZZ_DIR}/artifacts)
  add_test(NAME ${name}
           COMMAND ${name} -max_total_time=${FIRL_FUZZ_SECONDS} -timeout=5 -rss_limit_mb=1024
                   -print_final_stats=1 -artifact_prefix=${FIRL_FUZZ_DIR}/artifacts/${name}-
                   ${FIRL_FUZZ_DIR}/corpus/${name} ${FIRL_FUZZ_SEEDS}/${F_SEEDS})
  math(EXPR timeout "${FIRL_FUZZ_SECONDS} + 120")
  set_tests_properties(${name} PROPERTIES
    LABELS fuzz TIMEOUT ${timeout}
    ENVIRONMENT "UBSAN_OPTIONS=print_stacktrace=1;ASAN_OPTIONS=detect_leaks=1")
endfunction()

firl_fuzzer(fuzz_config SEEDS config LIBS firl_config)
firl_fuzzer(fuzz_safetensors SEEDS safetensors LIBS firl_policy)
firl_fuzzer(fuzz_weights_msg SEEDS weights_msg LIBS firl_policy)
firl_fuzzer(fuzz_mcap SEEDS mcap LIBS firl_mcap)
firl_fuzzer(fuzz_export_filter SEEDS export LIBS firl_dds)
