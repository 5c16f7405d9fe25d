# test_coordinator_restart (learner): short deterministic training with 4 agent processes on a
# 2x2 lattice, 2 episodes of 40 rounds, small batch and buffer, a checkpoint after every episode.
# The coordinator is SIGKILLed in episode 1 and started again with --resume. (The free-running
# case of the test replaces `deterministic: true`.)
seed: 23
world:
  lattice_rows: 2
  lattice_cols: 2
  phenomena:
    - center: [250, 250]
      amplitude: 1.0
      sigma: 100
episode:
  rounds: 40
  episodes: 2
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
