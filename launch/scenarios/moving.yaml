# Test "Moving": one Gaussian starting uniform in [200, 800]^2 and moving in a straight line at
# 5 m/s in a direction drawn uniform per run (direction_deg omitted = random); 64 runs.
world:
  phenomena:
    - center_uniform: [200, 800]
      amplitude: 1.0
      sigma: 100
      speed: 5
episode:
  episodes: 64
