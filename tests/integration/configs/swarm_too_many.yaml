# test_swarm: 1 056 agents, more than a perception over DDS can name as neighbours (1 024 + 1):
# the coordinator must refuse at start, naming the limit, before waiting for anyone.
world:
  lattice_rows: 33
  lattice_cols: 32
episode:
  rounds: 5
  episodes: 1
agent:
  policy: field-following
coordinator:
  discovery_timeout_s: 4
