# test_agent_process: 4 agents on a 2x2 lattice (all neighbours of each other), learned policy;
# generous deadlines so that nothing is late even under injected traffic.
seed: 11
world:
  lattice_rows: 2
  lattice_cols: 2
  phenomena:
    - center: [250, 250]
      amplitude: 1.0
      sigma: 100
episode:
  rounds: 600
  episodes: 1
agent:
  policy: learned
  export_deadline_ms: 5000
coordinator:
  decision_deadline_ms: 10000
  discovery_timeout_s: 30
