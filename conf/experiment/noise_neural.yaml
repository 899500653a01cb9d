# @package _global_
# Neural noise ladder, on the test views only (training is taught clean views), one knob at a
# time: noise.pn (grey levels, sd added to each PN, i.e. each 33x33 grey pixel, rounded and
# clipped) for perfect memory, InfoMax on the pixels, FlyHash (kappa 0.05) and LSH at N_KC =
# 8000; noise.kc_swap (fraction f: round(f * active KCs) of each code swapped for inactive KCs)
# for the two binary codes, FlyHash and LSH, only. Stored-memory readout, 20 trials a cell.
#   python -m mbnav.run -m experiment=noise_neural            # 22 jobs x 20 trials (joblib)
#   python -m mbnav.report outputs/multirun/noise_neural --no-capacity
# Same seed in every cell: trial i starts from the same pose whatever the model. Levels:
# docs/noise.md.
defaults:
  - override /readout: memory

trials: 20

hydra:
  sweeper:
    order: given    # the grids' order: the cheaper models first, LSH last
    grids:
      # perfect memory: the baseline (every knob at none), then each knob's levels
      - encoder: perfect
      - encoder: perfect
        noise.pn: [32.0, 64.0, 128.0]
      # FlyHash: the baseline (every knob at none), then each knob's levels
      - encoder: flyhash
        encoder.kappa: 0.05
        encoder.n_kc: 8000
      - encoder: flyhash
        encoder.kappa: 0.05
        encoder.n_kc: 8000
        noise.pn: [32.0, 64.0, 128.0]
      - encoder: flyhash
        encoder.kappa: 0.05
        encoder.n_kc: 8000
        noise.kc_swap: [0.3, 0.6, 0.9]
      # InfoMax on the pixels: the baseline (every knob at none), then each knob's levels
      - encoder: perfect
        readout: infomax
      - encoder: perfect
        readout: infomax
        noise.pn: [32.0, 64.0, 128.0]
      # LSH: the baseline (every knob at none), then each knob's levels
      - encoder: lsh
        encoder.n_kc: 8000
      - encoder: lsh
        encoder.n_kc: 8000
        noise.pn: [32.0, 64.0, 128.0]
      - encoder: lsh
        encoder.n_kc: 8000
        noise.kc_swap: [0.3, 0.6, 0.9]
