# The swarm as processes: firl-coordinator with firl-agent processes over DDS.
firl_integration_test(test_swarm SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_swarm.cpp
                      LIBS firl_process firl_policy TIMEOUT 240)
add_dependencies(test_swarm dds_inject firl-agent firl-coordinator)
# The coordinator SIGKILLed mid-episode and started again (agents idle meanwhile, --resume).
firl_integration_test(test_coordinator_restart SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_coordinator_restart.cpp
                      LIBS firl_process TIMEOUT 180)
add_dependencies(test_coordinator_restart firl-agent firl-coordinator)
if(TARGET firl-learner)
  add_dependencies(test_coordinator_restart firl-learner)
endif()
