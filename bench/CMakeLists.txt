# Benchmarks (Google Benchmark; built in Release). bench_policy: one agent's decision latency,
# Eigen vs libtorch. bench_learner: DQN updates/s (run_learner_bench.sh runs the thread
# combinations and the Python peers into one table).
if(TARGET firl_qnet_torch)
  add_executable(bench_policy bench_policy.cpp)
  target_link_libraries(bench_policy PRIVATE firl_policy firl_qnet_torch benchmark::benchmark)
endif()
if(TARGET firl_dqn)
  add_executable(bench_learner bench_learner.cpp)
  target_link_libraries(bench_learner PRIVATE firl_dqn firl_replay firl_policy)
endif()
# bench_weights: weight-push latency from one publisher to N agent processes (no libtorch).
add_executable(bench_weights bench_weights.cpp)
target_link_libraries(bench_weights PRIVATE firl_dds firl_config firl_policy firl_process)
add_dependencies(bench_weights firl-agent)
# bench_world: one world round (step, coverage) at 25, 100 and 200 agents.
add_executable(bench_world bench_world.cpp)
target_link_libraries(bench_world PRIVATE firl_world benchmark::benchmark)
# bench_floor: the machine's floor under firl's round (N processes exchanging its datagrams over
# UDP on 127.0.0.1, no DDS): what the cores charge per agent and datagram as N grows.
add_executable(bench_floor bench_floor.cpp)
