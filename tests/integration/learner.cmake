if(TARGET firl-learner)  # the learner exists only in builds with libtorch
# firl-learner as a process: repeatable deterministic training, learning, resume after a kill.
firl_integration_test(test_learner_process SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_learner_process.cpp
                      LIBS firl_process firl_dqn TIMEOUT 300)
add_dependencies(test_learner_process dds_inject firl-learner firl-agent firl-coordinator)
# Learning over a short budget: ~50-70 s here, so labelled system.
firl_integration_test(test_learner_process_learning SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_learner_process_learning.cpp
                      LIBS firl_process LABEL system TIMEOUT 400)
add_dependencies(test_learner_process_learning firl-learner firl-coordinator)
endif()
