# Multi-process tests of firl-agent, and dds_inject: a test tool that publishes malformed or
# helper traffic on a test's domain (see its header).
add_executable(dds_inject ${CMAKE_CURRENT_LIST_DIR}/dds_inject.cpp)
target_link_libraries(dds_inject PRIVATE firl_dds firl_policy)
set_target_properties(dds_inject PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

firl_integration_test(test_agent_process SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_agent_process.cpp
                      LIBS firl_process firl_policy TIMEOUT 180)
add_dependencies(test_agent_process dds_inject firl-agent firl-coordinator)
