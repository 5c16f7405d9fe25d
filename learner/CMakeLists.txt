# The learner's libraries. firl_replay is torch-free (graph replay buffers); firl_qnet_torch holds
# the libtorch Q-networks and batch builders; firl_dqn is the DQN trainer (torch hidden behind a
# torch-free header). main.cpp / the learner node are added by their owner.
add_library(firl_replay
  replay_buffer.cpp
)
target_link_libraries(firl_replay PUBLIC firl_protocol)

# OpenBLAS's settings for the learner (torch-free: firl launch uses it too).
add_library(firl_blas blas.cpp)
target_link_libraries(firl_blas PUBLIC firl_config PRIVATE ${CMAKE_DL_LIBS})

add_library(firl_qnet_torch
  qnet_torch.cpp
)
target_link_libraries(firl_qnet_torch PUBLIC firl_policy firl_protocol ${TORCH_LIBRARIES})

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/dqn.cpp)
  add_library(firl_dqn
    dqn.cpp
  )
  target_link_libraries(firl_dqn PUBLIC firl_replay firl_policy firl_protocol firl_blas PRIVATE firl_qnet_torch)
endif()

# --- executables (lead) ---
add_executable(firl-learner main.cpp learner_node.cpp)
target_link_libraries(firl-learner PRIVATE firl_dqn firl_dds firl_config firl_process CLI11::CLI11)
install(TARGETS firl-learner RUNTIME DESTINATION bin)
