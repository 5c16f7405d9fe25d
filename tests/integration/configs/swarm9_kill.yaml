# test_swarm: 9 field-following agents, short deadlines so that a dead agent costs little per
# round (its neighbours wait export_deadline_ms, the coordinator decision_deadline_ms).
seed: 7
world:
  lattice_rows: 3
  lattice_cols: 3
  phenomena:
    - center: [450, 450]
      amplitude: 1.0
      sigma: 100
episode:
  rounds: 300
  episodes: 1
agent:
  policy: field-following
  export_deadline_ms: 40
coordinator:
  decision_deadline_ms: 100
  discovery_timeout_s: 30
