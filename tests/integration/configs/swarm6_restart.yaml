# test_coordinator_restart: 6 field-following agents on a 2x3 lattice around the phenomenon. The
# first episode is far longer than the test (its coordinator is SIGKILLed in it); the restarted
# coordinator gets short episodes from a scenario overlay. Deadlines are generous: a round in
# which every agent answers never waits for them, and nothing may be held after the restart.
seed: 31
world:
  lattice_rows: 2
  lattice_cols: 3
  phenomena:
    - center: [350, 250]
      amplitude: 1.0
      sigma: 100
episode:
  rounds: 100000
  episodes: 1
agent:
  policy: field-following
  export_deadline_ms: 1000
coordinator:
  decision_deadline_ms: 2000
  discovery_timeout_s: 20
