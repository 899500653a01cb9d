# @package _global_
# InfoMax (readout=infomax on the 726 pixels, encoder=perfect) in the paper's grid: a ladder of
# hidden units N_H, so that its weights (726 * N_H float32: 23,232 bits at N_H = 1 ... 1.49 Mbit
# at 64) span the bits of the grid's hashes (25 views * N_KC: 6,250 ... 800,000), plus the
# default N_H = 726 (16.9 Mbit). 100 trials a cell, world seed 0, the paper route, seed 0: trial i
# uses W's start seed i and the grid's start noise i, as every cell of experiment=paper_fig3.
#   python -m mbnav.run -m experiment=infomax_grid          # 10 jobs x 100 trials on joblib
#   python -m mbnav.run -m experiment=infomax_grid trials=10   # a quick look (same folders)
# The learning rate eta: the largest of eta * N_H in {1, 0.5, 0.25} at which W stays finite for
# all 100 trials' starts (seeds 0..99) on the paper route's 25 views (at eta * N_H = 1, 17 of
# the 100 starts diverge at N_H = 1, 15 at 2, 14 at 4, 5 at 8; none at 16..64; at 0.5: 7, 3, 1,
# 0): eta * N_H = 0.25 at N_H = 1, 2, 4; 0.5 at 8; 1 at 16, 32, 64; the default 2e-3 at 726.
# Rate sensitivity at N_H = 16: eta * N_H = 0.25 and 0.5 beside the ladder's 1 (1.5 diverges
# for 17 of the 100 starts).
# Results: outputs/multirun/infomax_grid/<overrides>/ (docs/infomax.md, docs/results.md).
defaults:
  - override /encoder: perfect
  - override /readout: infomax

trials: 100

hydra:
  sweeper:
    grids:
      - readout.n_hidden: 1
        readout.learning_rate: 0.25
      - readout.n_hidden: 2
        readout.learning_rate: 0.125
      - readout.n_hidden: 4
        readout.learning_rate: 0.0625
      - readout.n_hidden: 8
        readout.learning_rate: 0.0625
      - readout.n_hidden: 16
        readout.learning_rate: 0.0625
      - readout.n_hidden: 32
        readout.learning_rate: 0.03125
      - readout.n_hidden: 64
        readout.learning_rate: 0.015625
      - readout.n_hidden: 726
        readout.learning_rate: 0.002
      - readout.n_hidden: 16
        readout.learning_rate: 0.015625
      - readout.n_hidden: 16
        readout.learning_rate: 0.03125
