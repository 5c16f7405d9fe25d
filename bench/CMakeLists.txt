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
if(FIRL_BUILD_TESTS)
  # Smoke tests of the floor: a swarm of 4 agent processes with a chained working set runs its
  # rounds (a row for N = 4 with a non-zero rate), and a stride off the cache lines is refused.
  add_test(NAME BenchFloor.ChainedWorkingSetRuns
           COMMAND bench_floor --agents 4 --neighbours 2 --seconds 0.5 --repeats 1 --touch 8 --chase)
  set_tests_properties(BenchFloor.ChainedWorkingSetRuns PROPERTIES
                       PASS_REGULAR_EXPRESSION "in a random chain.*\n4 +[1-9][0-9]*\\.[0-9]" TIMEOUT 60)
  add_test(NAME BenchFloor.RefusesAStrideOffTheLines COMMAND bench_floor --touch 8 --stride 100)
  set_tests_properties(BenchFloor.RefusesAStrideOffTheLines PROPERTIES
                       PASS_REGULAR_EXPRESSION "--stride: '100' is not a multiple of 64" TIMEOUT 20)
endif()
