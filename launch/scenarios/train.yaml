# Training scenario of the case study: one static Gaussian at (750, 750), top right of the
# 1000 x 1000 m lattice; 100 training episodes (agents' jitter new each episode).
world:
  phenomena:
    - center: [750, 750]
      amplitude: 1.0
      sigma: 100
      speed: 0
episode:
  episodes: 100
