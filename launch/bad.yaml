# A deliberately malformed config, kept to show (and test) the error message:
#   firl-coordinator --config launch/bad.yaml
#   launch/bad.yaml:7: key 'comm_range': expected a positive number, got 'abc'
seed: 1
world:
  lattice_rows: 5
  comm_range: abc
