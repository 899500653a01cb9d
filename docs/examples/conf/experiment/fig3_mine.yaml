# @package _global_
# The paper's Fig. 3 grid (mbnav's experiment=paper_fig3) with the encoder of mymodel.py added:
#   python -m mbnav.run -m hydra.searchpath=[file://conf] experiment=fig3_mine
# A grid list replaces the one it overrides, so every grid to run is written out here.
defaults:
  - override /readout: memory

trials: 100

hydra:
  sweeper:
    grids:
      - encoder: flyhash
        encoder.kappa: [0.05, 0.1, 0.5]
        encoder.n_kc: [250, 500, 1000, 2000, 4000, 8000, 16000, 32000]
      - encoder: lsh
        encoder.n_kc: [250, 500, 1000, 2000, 4000, 8000, 16000, 32000]
      - encoder: perfect
      - encoder: random_projection
        encoder.n_kc: [250, 500, 1000, 2000, 4000, 8000]
