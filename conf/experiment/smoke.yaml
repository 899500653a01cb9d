# @package _global_
# A tiny, fast sweep to check an installation or a launcher end to end (2 jobs x 2 trials):
#   python -m mbnav.run -m experiment=smoke
#   python -m mbnav.run -m experiment=smoke hydra/launcher=submitit_local
defaults:
  - override /route: living

trials: 2
figures: false

hydra:
  sweeper:
    grids:
      - encoder: flyhash
        encoder.n_kc: 500
      - encoder: lsh
        encoder.n_kc: 500
