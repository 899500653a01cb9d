# @package _global_
# Stored memory against one plastic MBON on the same FlyHash codes:
# kappa in {0.05, 0.1} x readout in {memory, mbon} x N_KC in {250, 1000, 4000, 16000, 32000}: 20 jobs.
#   python -m mbnav.run -m experiment=memory_vs_mbon [trials=...] [readout.learning_rate=...]
# (readout.learning_rate on the command line reaches only the MBON jobs' config, so narrow the
#  sweep with readout=mbon when you set it.)
defaults:
  - override /encoder: flyhash

trials: 50

hydra:
  sweeper:
    grids:
      - readout: [memory, mbon]
        encoder.kappa: [0.05, 0.1]
        encoder.n_kc: [250, 1000, 4000, 16000, 32000]
