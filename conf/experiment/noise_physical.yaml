# @package _global_
# Physical noise ladder: each wheel knob from none to where perfect memory fails (or to the
# knob's limit), one knob at a time with the others at none, for perfect memory, InfoMax on the
# pixels, FlyHash (kappa 0.05) and LSH at N_KC = 8000; stored-memory readout, 20 trials a cell.
#   python -m mbnav.run -m experiment=noise_physical          # 40 jobs x 20 trials (joblib)
#   python -m mbnav.report outputs/multirun/noise_physical --no-capacity
# noise.wheel: rad/s, sd added to each wheel's speed each 0.1 s period (the wheels turn at about
#   2.3 rad/s at the test speed 0.14 m/s); noise.wheel_gain: sd g of each wheel's speed factor
#   1 + N(0, g) each period; noise.wheel_bias: b, left wheel x (1 - b/2), right x (1 + b/2) for
#   the whole trial. The default noise.motor (0.02 rad/s on omega) stays on, as in every run.
# Same seed in every cell: trial i starts from the same pose (rng [seed, i]) whatever the model,
# so cells pair up by trial (mbnav.analysis.noise.paired_by_start). Levels: docs/noise.md.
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
        noise.wheel: [4.0, 8.0, 16.0]
      - encoder: perfect
        noise.wheel_gain: [0.25, 0.5, 1.0]
      - encoder: perfect
        noise.wheel_bias: [0.1, 0.25, 0.5]
      # FlyHash: the baseline (every knob at none), then each knob's levels
      - encoder: flyhash
        encoder.kappa: 0.05
        encoder.n_kc: 8000
      - encoder: flyhash
        encoder.kappa: 0.05
        encoder.n_kc: 8000
        noise.wheel: [4.0, 8.0, 16.0]
      - encoder: flyhash
        encoder.kappa: 0.05
        encoder.n_kc: 8000
        noise.wheel_gain: [0.25, 0.5, 1.0]
      - encoder: flyhash
        encoder.kappa: 0.05
        encoder.n_kc: 8000
        noise.wheel_bias: [0.1, 0.25, 0.5]
      # InfoMax on the pixels: the baseline (every knob at none), then each knob's levels
      - encoder: perfect
        readout: infomax
      - encoder: perfect
        readout: infomax
        noise.wheel: [4.0, 8.0, 16.0]
      - encoder: perfect
        readout: infomax
        noise.wheel_gain: [0.25, 0.5, 1.0]
      - encoder: perfect
        readout: infomax
        noise.wheel_bias: [0.1, 0.25, 0.5]
      # LSH: the baseline (every knob at none), then each knob's levels
      - encoder: lsh
        encoder.n_kc: 8000
      - encoder: lsh
        encoder.n_kc: 8000
        noise.wheel: [4.0, 8.0, 16.0]
      - encoder: lsh
        encoder.n_kc: 8000
        noise.wheel_gain: [0.25, 0.5, 1.0]
      - encoder: lsh
        encoder.n_kc: 8000
        noise.wheel_bias: [0.1, 0.25, 0.5]
