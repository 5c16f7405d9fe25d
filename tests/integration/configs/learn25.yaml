# test_learner_process: does training improve coverage within a short budget? 25 agents, the
# training scenario's phenomenon at (750, 750), 14 episodes of 100 rounds, in-process agents.
# Faster than the case study (lr 5e-4, 2 updates per round, target sync 100, epsilon decay 0.3):
# with these, coverage rose from ~0.14 to ~0.33 while the same schedule with lr 1e-9 (no learning)
# fell from 0.10 to 0.05 (the untrained greedy policy is worse than random moves).
seed: 1
episode:
  rounds: 100
  episodes: 14
agent:
  policy: learned
learner:
  batch: 32
  buffer: 1000
  lr: 0.0005
  updates_per_round: 2
  target_sync: 100
  eps_decay: 0.3
  weights_every: 25
  deterministic: true
coordinator:
  learner_timeout_s: 60
