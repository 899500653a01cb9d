# @package _global_
# The probe that chose the noise ladders' levels (docs/noise.md): perfect memory with every knob
# at none and at three levels of each knob, FlyHash (kappa 0.05, N_KC 8000) over noise.kc_swap
# (which perfect memory does not have), 10 trials a cell, world seed 0, the paper route; 26 jobs.
#   python -m mbnav.run -m experiment=noise_probe figures=false
# Each ladder (noise_physical, noise_visual, noise_neural) then runs from none to about where
# perfect memory fails here, or to the knob's limit where it never does.
defaults:
  - override /readout: memory
trials: 10
hydra:
  sweeper:
    grids:
      - encoder: perfect          # the baseline: every knob at none
      - encoder: perfect
        noise.wheel: [4.0, 8.0, 16.0]
      - encoder: perfect
        noise.wheel_gain: [0.25, 0.5, 1.0]
      - encoder: perfect
        noise.wheel_bias: [0.25, 0.5, 1.0]
      - encoder: perfect
        noise.light_angle: [45.0, 90.0, 180.0]
      - encoder: perfect
        noise.ambient: [-0.5, 0.5, 1.0]
      - encoder: perfect
        noise.camera_height: [0.1, 0.2, 0.4]
      - encoder: perfect
        noise.pn: [32.0, 64.0, 128.0]
      - encoder: flyhash
        encoder.kappa: 0.05
        encoder.n_kc: 8000
        noise.kc_swap: [0.0, 0.1, 0.3, 0.6]
