# test_learner_process (resume): the short training of learner9.yaml with 100-round episodes, a
# checkpoint after every episode; the learner is killed mid-episode 1 and resumed.
# (seed, lattice, phenomenon and learner as in learner9.yaml)
seed: 21
world:
  lattice_rows: 3
  lattice_cols: 3
  phenomena:
    - center: [450, 450]
      amplitude: 1.0
      sigma: 100
episode:
  rounds: 100
  episodes: 3
agent:
  policy: learned
  export_deadline_ms: 5000
learner:
  batch: 8
  buffer: 200
  weights_every: 10
  deterministic: true
  checkpoint_every: 1
coordinator:
  decision_deadline_ms: 10000
  discovery_timeout_s: 30
  learner_timeout_s: 60
