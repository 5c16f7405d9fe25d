# Test "Two Zones": static Gaussians at (700, 700) and (200, 200); 64 runs (the agents' jitter
# varies). Metrics also report each zone's coverage and agents inside.
world:
  phenomena:
    - center: [700, 700]
      amplitude: 1.0
      sigma: 100
      speed: 0
    - center: [200, 200]
      amplitude: 1.0
      sigma: 100
      speed: 0
episode:
  episodes: 64
