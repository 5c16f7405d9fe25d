# The swarm as processes: firl-coordinator with firl-agent processes over DDS.
firl_integration_test(test_swarm SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_swarm.cpp
                      LIBS firl_process firl_policy TIMEOUT 240)
add_dependencies(test_swarm dds_inject firl-agent firl-coordinator)
