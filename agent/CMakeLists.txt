# firl_agent: the agent's logic as a library (field-calculus runtime, the FIRL program, policies,
# the pure agent core and the in-memory exchange). No DDS, no libtorch.
add_library(firl_agent
  field.cpp
  firl_program.cpp
  field_following.cpp
  learned_policy.cpp
  agent_core.cpp
  exchange.cpp
)
target_link_libraries(firl_agent
  PUBLIC firl_protocol firl_policy
)

# --- executables (lead) ---
add_executable(firl-agent main.cpp agent_node.cpp)
target_link_libraries(firl-agent PRIVATE firl_agent firl_world firl_dds firl_config firl_process CLI11::CLI11)
install(TARGETS firl-agent RUNTIME DESTINATION bin)
