# Test "Zone Fixed": one static Gaussian whose centre is drawn uniform in [200, 800]^2 per run;
# 64 runs (seeds).
world:
  phenomena:
    - center_uniform: [200, 800]
      amplitude: 1.0
      sigma: 100
      speed: 0
episode:
  episodes: 64
