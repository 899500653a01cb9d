# @package _global_
# A difficulty ladder: success against N_KC at four levels of sensor noise, so that the encoders
# can be compared where they differ (results: docs/ladder.md).
#   python -m mbnav.run -m experiment=ladder                    # 68 jobs x 100 trials (33 min, 2 cores)
#   python -m mbnav.run -m experiment=ladder world=apartment_textured
# The knob is noise.image: Gaussian noise of sd sigma grey levels added to every pixel of each
# 48x48 render (clipped to [0, 255]), before the area resize to 33x33 and the 7x7 blur, which
# average it: the sd left in a view is 4.7, 11.7 and 16 grey levels at sigma = 64, 128 and 192,
# and the clipping brightens the view by 2, 8 and 12 (docs/ladder.md). 64 is a noisy small
# camera, 192 a very dark scene.
defaults:
  - override /readout: memory

trials: 100

hydra:
  sweeper:
    grids:
      - encoder: flyhash
        encoder.kappa: [0.05, 0.1, 0.5]
        encoder.n_kc: [250, 1000, 4000, 8000]
        noise.image: [0.0, 64.0, 128.0, 192.0]
      - encoder: lsh
        encoder.n_kc: [250, 1000, 4000, 8000]
        noise.image: [0.0, 64.0, 128.0, 192.0]
      - encoder: perfect
        noise.image: [0.0, 64.0, 128.0, 192.0]
