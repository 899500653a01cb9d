# @package _global_
# A quick suite: 4 test instances per world (suite=quick), 5 trials, a few cells of the grid:
# perfect memory, FlyHash kappa 0.05 and LSH at 1000 and 8000 KCs, the scanning MBON at 4000.
#   python -m mbnav.run -m experiment=suite_quick               # ~10 min on 2 cores
defaults:
  - override /route: random
  - override /readout: memory
  - override /suite: quick
trials: 5
hydra:
  sweeper:
    grids:
      - encoder: perfect
      - encoder: flyhash
        encoder.kappa: 0.05
        encoder.n_kc: [1000, 8000]
      - encoder: lsh
        encoder.n_kc: [1000, 8000]
      - encoder: flyhash
        encoder.kappa: 0.05
        encoder.n_kc: 4000
        readout: mbon_scan
