# test_agent_process: 4 field-following agents on a 2x2 lattice, a short episode (--id auto).
seed: 12
world:
  lattice_rows: 2
  lattice_cols: 2
  phenomena:
    - center: [250, 250]
      amplitude: 1.0
      sigma: 100
episode:
  rounds: 20
  episodes: 1
agent:
  policy: field-following
coordinator:
  discovery_timeout_s: 30
