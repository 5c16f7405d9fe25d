# test_learner_process: short deterministic training, 9 agents on a 3x3 lattice around the
# phenomenon, 2 episodes of 30 rounds, small batch and buffer; generous deadlines so that nothing
# is late with agent processes either.
seed: 21
world:
  lattice_rows: 3
  lattice_cols: 3
  phenomena:
    - center: [450, 450]
      amplitude: 1.0
      sigma: 100
episode:
  rounds: 30
  episodes: 2
agent:
  policy: learned
  export_deadline_ms: 5000
learner:
  batch: 8
  buffer: 200
  weights_every: 10
  deterministic: true
coordinator:
  decision_deadline_ms: 10000
  discovery_timeout_s: 30
  learner_timeout_s: 60
