# @package _global_
# Validity of the suite's instances from perfect memory alone (Euclidean distance on the raw
# pixels), 10 trials on every instance of the split; it writes into the suite's own folder, so
# experiment=suite then resumes these jobs instead of running them again.
#   python -m mbnav.run -m experiment=suite_validity              # suite=test
#   python -m mbnav.run -m experiment=suite_validity suite=tuning hydra.sweep.dir=outputs/multirun/suite_tuning
# An instance is valid when perfect memory succeeds in >= 9 of 10 (mbnav.analysis.suite.validity).
defaults:
  - override /route: random
  - override /readout: memory
  - override /suite: test
trials: 10
hydra:
  sweep:
    dir: outputs/multirun/suite
  sweeper:
    grids:
      - encoder: perfect
