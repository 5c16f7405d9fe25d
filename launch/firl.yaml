# firl default configuration: the case study of Aguzzi, Viroli and Esterle (ACSOS 2023).
# Every key is optional; omitted keys take these values. Scenarios (launch/scenarios/*.yaml)
# overlay their `world.phenomena` and `episode` on top of this file.
seed: 1
method: firl            # firl | gnn (GNN without field) | mlp
world:
  lattice_rows: 5       # 25 agents on a 5x5 lattice of 200 m cells over 1000 x 1000 m
  lattice_cols: 5
  lattice_spacing: 200
  lattice_origin_x: 100 # centre of the first cell
  lattice_origin_y: 100
  jitter: 12.5          # uniform +-12.5 m on both axes, new each episode
  comm_range: 300       # 1-hop neighbours within 300 m
  coverage_range: 75    # omega: diameter of each agent's monitored disc
  threshold: 0.18       # tau
  dt: 1
  headings: 18          # 18 headings x 3 speeds = 54 actions
  speeds: [0, 5, 10]
  coverage_cell: 1.0    # coverage raster, metres
  target_distance: 75   # d* of the coverage reward term
  phenomena:
    - center: [750, 750]
      amplitude: 1.0
      sigma: 100
      speed: 0
episode:
  rounds: 200
  episodes: 100
agent:
  policy: learned       # learned | field-following | random
  neighbour_timeout_rounds: 3
  neighbour_timeout_s: 5
  export_deadline_ms: 200
  async_period_s: 1.0
  round_thread: dds     # dds: a synchronous round runs on the DDS thread that lets it go on | main
  epsilon: 0.0
network:
  hidden: 256
  hidden2: 256
  mlp_hidden: 64
learner:
  buffer: 1000
  batch: 32
  mlp_buffer: 10000
  mlp_batch: 512
  gamma: 0.99
  lr: 0.0001
  grad_clip: 1.0
  huber_delta: 1.0
  target_sync: 200
  eps_min: 0.02
  eps_max: 0.99
  eps_decay: 0.1
  weights_every: 50
  deterministic: true   # rounds wait for the weight push when one is due (the update overlaps the next
                        # round) and for every agent's exports and decision (up to 30 s each):
                        # repeatable given the seed, slower under load
  take_turns: true      # deterministic: train once the rounds wait for a push, leaving the cores to
                        # the agents until then (agent processes on this host; 1.1x faster episodes
                        # on 2 cores). false, or in-process agents: train beside the rounds
  threads: 1
  # OpenBLAS under libtorch (an OPENBLAS_* variable in the environment wins):
  blas_kernels: auto    # auto (Haswell's on an AVX2 CPU without AVX-512, else OpenBLAS's own
                        # choice) | openblas (its own choice) | a core name (Haswell, SkylakeX, Zen, ...)
  blas_threads: 2       # OpenBLAS threads; 0: one per core
  blas_thread_timeout: 4  # an idle OpenBLAS thread spins 2^n cycles before it sleeps (4..30; 0:
                        # OpenBLAS's 28, ~0.1 s of a core the agents need after every update)
dds:
  profile: local        # local (UDP on 127.0.0.1) | local-shm (+ shared memory) | local-udp | network | discovery-server
  domain: 0             # FIRL_DOMAIN overrides
  export_scope: radio   # radio: hear only agents within comm_range + export_margin | all
  export_margin: 50     # metres
  export_lead_ms: 30    # with a topic per agent the margin also covers what two agents close in this long
  filter_exports: true  # radio scope: send an export only to the agents that may use it (comm_range + a round of closing)
  export_slack: 8       # subscriptions kept beyond those wanted before the scope narrows
  rematch_after_s: 30   # discovery-server profile: an endpoint unmatched this long is made again (0: never)
  scope_by: auto        # per-agent traffic in a partition (partition) or on a topic of its own
                        # (topic: a discovery server then relays only what an agent shares);
                        # auto: topic with the discovery-server profile, else partition
coordinator:
  decision_deadline_ms: 500
  discovery_timeout_s: 30
