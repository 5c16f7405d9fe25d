# test_swarm: 25 field-following agents, one short episode; generous deadlines so that no
# decision or export is ever late (the multi-process run must equal the in-process one).
seed: 3
world:
  lattice_rows: 5
  lattice_cols: 5
episode:
  rounds: 25
  episodes: 1
agent:
  policy: field-following
  export_deadline_ms: 5000
coordinator:
  decision_deadline_ms: 10000
  discovery_timeout_s: 40
