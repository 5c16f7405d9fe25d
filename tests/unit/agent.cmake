# Unit tests of the agent library (firl_agent): field-calculus runtime, FIRL program, policies,
# agent core and in-process swarm.
firl_unit_test(test_field
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_field.cpp
  LIBS firl_agent)
firl_unit_test(test_agent_core
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_agent_core.cpp
  LIBS firl_agent firl_policy firl_world firl_config)
firl_unit_test(test_resend_schedule
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_resend_schedule.cpp
  LIBS firl_agent)
firl_unit_test(test_export_scope
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_export_scope.cpp
  LIBS firl_agent)
firl_unit_test(test_silence_watch
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_silence_watch.cpp
  LIBS firl_agent)
