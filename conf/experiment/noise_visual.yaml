# @package _global_
# Visual noise ladder: the test scene differs from the training one, one knob at a time with the
# others at none, for perfect memory, InfoMax on the pixels, FlyHash (kappa 0.05) and LSH at
# N_KC = 8000; stored-memory readout, 20 trials a cell. The training views keep today's scene.
#   python -m mbnav.run -m experiment=noise_visual            # 40 jobs x 20 trials (joblib)
#   python -m mbnav.report outputs/multirun/noise_visual --no-capacity
# noise.light_angle: degrees the directional light turns about z at test; noise.ambient: added
# to the ambient light coefficient (0.85) at test; noise.camera_height: m added to the camera's
# height (0.6 m) at test.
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
        noise.light_angle: [30.0, 60.0, 90.0]
      - encoder: perfect
        noise.ambient: [-0.1, -0.25, -0.5]
      - encoder: perfect
        noise.camera_height: [0.02, 0.05, 0.1]
      # FlyHash: the baseline (every knob at none), then each knob's levels
      - encoder: flyhash
        encoder.kappa: 0.05
        encoder.n_kc: 8000
      - encoder: flyhash
        encoder.kappa: 0.05
        encoder.n_kc: 8000
        noise.light_angle: [30.0, 60.0, 90.0]
      - encoder: flyhash
        encoder.kappa: 0.05
        encoder.n_kc: 8000
        noise.ambient: [-0.1, -0.25, -0.5]
      - encoder: flyhash
        encoder.kappa: 0.05
        encoder.n_kc: 8000
        noise.camera_height: [0.02, 0.05, 0.1]
      # InfoMax on the pixels: the baseline (every knob at none), then each knob's levels
      - encoder: perfect
        readout: infomax
      - encoder: perfect
        readout: infomax
        noise.light_angle: [30.0, 60.0, 90.0]
      - encoder: perfect
        readout: infomax
        noise.ambient: [-0.1, -0.25, -0.5]
      - encoder: perfect
        readout: infomax
        noise.camera_height: [0.02, 0.05, 0.1]
      # LSH: the baseline (every knob at none), then each knob's levels
      - encoder: lsh
        encoder.n_kc: 8000
      - encoder: lsh
        encoder.n_kc: 8000
        noise.light_angle: [30.0, 60.0, 90.0]
      - encoder: lsh
        encoder.n_kc: 8000
        noise.ambient: [-0.1, -0.25, -0.5]
      - encoder: lsh
        encoder.n_kc: 8000
        noise.camera_height: [0.02, 0.05, 0.1]
