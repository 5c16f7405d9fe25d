firl_integration_test(test_launch SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_launch.cpp LIBS firl_process TIMEOUT 400)
add_dependencies(test_launch firl firl-agent firl-coordinator)

# Multi-host: namespaces + bridge, all traffic over real UDP (needs root; skipped otherwise).
if(TARGET firl-learner)
  foreach(mode multicast discovery-server)
    add_test(NAME netns_swarm_${mode}
             COMMAND ${CMAKE_CURRENT_LIST_DIR}/netns_swarm.sh ${CMAKE_BINARY_DIR}/bin ${mode})
    set_tests_properties(netns_swarm_${mode} PROPERTIES LABELS system TIMEOUT 300 SKIP_RETURN_CODE 77)
  endforeach()
endif()

firl_integration_test(test_trace_equivalence SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_trace_equivalence.cpp
                      LIBS firl_process TIMEOUT 300)
add_dependencies(test_trace_equivalence firl-agent firl-coordinator)

# Lossy network (Fast DDS test transport, in a namespace with loopback only; needs root).
add_test(NAME netns_lossy COMMAND ${CMAKE_CURRENT_LIST_DIR}/netns_lossy.sh ${CMAKE_BINARY_DIR}/bin)
# 30 % loss of exports too (over the transports since session 22): ~3.5 min, of it ~3 min the
# patient run, whose repairs grow to 1.6 s (agent/resend_schedule.hpp).
set_tests_properties(netns_lossy PROPERTIES LABELS system TIMEOUT 900 SKIP_RETURN_CODE 77)

# The same topology in real containers (podman; images from debootstrap, cached by hash).
if(TARGET firl-learner)
  add_test(NAME container_swarm COMMAND ${CMAKE_CURRENT_LIST_DIR}/container_swarm.sh ${CMAKE_BINARY_DIR}/bin)
  set_tests_properties(container_swarm PROPERTIES LABELS "container;system" TIMEOUT 1500
                       SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
endif()
