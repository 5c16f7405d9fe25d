# Learner unit tests: libtorch Q-networks vs the Eigen policy, replay buffers, DQN trainer.
if(TARGET firl_qnet_torch)
  firl_unit_test(test_qnet_torch
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_qnet_torch.cpp
    LIBS firl_qnet_torch firl_policy
  )
endif()
if(TARGET firl_dqn)
  firl_unit_test(test_learner
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_learner.cpp
    LIBS firl_dqn firl_replay firl_policy
  )
endif()
