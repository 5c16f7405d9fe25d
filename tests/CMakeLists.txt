# Test helpers: firl_unit_test(NAME SOURCES ... LIBS ...) builds one gtest binary labelled `unit`;
# the target firl_unit_tests builds them all (and only them), e.g. for the sanitizer build.
add_custom_target(firl_unit_tests)
function(firl_unit_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  add_dependencies(firl_unit_tests ${name})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  gtest_discover_tests(${name} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endfunction()

# Integration tests start real processes from <build>/bin; they get a domain id each.
function(firl_integration_test name)
  cmake_parse_arguments(T "" "LABEL;TIMEOUT" "SOURCES;LIBS" ${ARGN})
  if(NOT T_LABEL)
    set(T_LABEL integration)
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE FIRL_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                                             FIRL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  gtest_discover_tests(${name} PROPERTIES LABELS ${T_LABEL} TIMEOUT ${T_TIMEOUT} DISCOVERY_TIMEOUT 60)
endfunction()

# One file per component, each owned with its component.
foreach(part config dds policy agent world learner launch recorder viewer security)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/unit/${part}.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/unit/${part}.cmake)
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/integration/${part}.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/integration/${part}.cmake)
  endif()
endforeach()
