# The world of the case study (model, state, step, sensing, neighbourhood, rewards) and the
# per-step metrics (coverage, zones, graph steps). No DDS, no libtorch: usable by tests, benches,
# the coordinator and offline tools.
add_library(firl_world STATIC
  world.cpp
  coverage.cpp
  neighbourhood.cpp
)
target_link_libraries(firl_world PUBLIC firl_protocol)

# --- executables (lead) ---
add_library(firl_coordinator coordinator_app.cpp swarm_link.cpp run_files.cpp)
target_link_libraries(firl_coordinator PUBLIC firl_world firl_agent firl_dds firl_policy firl_config)

add_executable(firl-coordinator main.cpp)
target_link_libraries(firl-coordinator PRIVATE firl_coordinator firl_process CLI11::CLI11)
install(TARGETS firl-coordinator RUNTIME DESTINATION bin)
