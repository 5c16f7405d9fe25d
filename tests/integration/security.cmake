# DDS-Security (dds.security): unauthenticated and unauthorised participants reach no agent, a
# secure swarm trains with one `firl launch`, bad files are named. Each test makes its PKI with
# scripts/make_security.sh (and the rogue files with make_rogue_security.sh) in its run folder.
if(TARGET firl-learner)  # the swarm test trains
  firl_integration_test(test_security SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_security.cpp
                        LIBS firl_process firl_policy TIMEOUT 600)
  add_dependencies(test_security dds_inject firl firl-agent firl-coordinator firl-learner)
endif()
