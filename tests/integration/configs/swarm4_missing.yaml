# test_swarm: 4 agents expected, one never started: the coordinator must give up quickly.
world:
  lattice_rows: 2
  lattice_cols: 2
episode:
  rounds: 5
  episodes: 1
agent:
  policy: field-following
coordinator:
  discovery_timeout_s: 4
