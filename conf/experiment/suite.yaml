# @package _global_
# The paper's comparison over a suite of instances (world, world seed, random route): every cell
# of the paper's grid (FlyHash kappa 0.05 / 0.1 / 0.5 and LSH at N_KC 250-32,000, perfect memory)
# and the readouts memory, mbon and mbon_scan (FlyHash kappa 0.05, N_KC 1000 / 4000 / 16,000), on
# every instance of the split (suite=test: 2 worlds x 20 instances), 10 trials each, with the same
# start noise and encoder seeds across models.
#   python -m mbnav.run -m experiment=suite                      # the test split
#   python -m mbnav.run -m experiment=suite suite=tuning         # the tuning split
#   python -m mbnav.report outputs/multirun/suite                # validity, pooled tables, figures
# An instance is valid when perfect memory succeeds in >= 9 of its 10 trials (mbnav.analysis.suite).
defaults:
  - override /route: random
  - override /readout: memory
  - override /suite: test
trials: 10
hydra:
  sweeper:
    grids:
      - encoder: flyhash
        encoder.kappa: [0.05, 0.1, 0.5]
        encoder.n_kc: [250, 500, 1000, 2000, 4000, 8000, 16000, 32000]
      - encoder: lsh
        encoder.n_kc: [250, 500, 1000, 2000, 4000, 8000, 16000, 32000]
      - encoder: perfect
      - encoder: flyhash
        encoder.kappa: 0.05
        encoder.n_kc: [1000, 4000, 16000]
        readout: [mbon, mbon_scan]
