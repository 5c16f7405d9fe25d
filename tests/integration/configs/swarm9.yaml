# test_swarm: 9 agents on a 3x3 lattice (the centre one, 4, neighbours all others), learned policy
# from a file; generous deadlines so that nothing is ever late.
seed: 5
world:
  lattice_rows: 3
  lattice_cols: 3
  phenomena:
    - center: [450, 450]
      amplitude: 1.0
      sigma: 100
episode:
  rounds: 25
  episodes: 1
agent:
  policy: learned
  export_deadline_ms: 5000
coordinator:
  decision_deadline_ms: 10000
  discovery_timeout_s: 30
