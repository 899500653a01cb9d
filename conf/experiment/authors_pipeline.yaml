# @package _global_
# The paper's grid under the authors' own image pipeline: 256x256 renders resized to 33x33 with
# cv2.resize's default bilinear interpolation (today's default: 48x48, area). A 256^2 render costs
# about 25 ms (20x the default's), so this grid is smaller: FlyHash kappa = 0.05 and LSH at
# N_KC in {250, 1000, 4000, 16000}, plus perfect memory, 20 trials each (9 jobs).
#   python -m mbnav.run -m experiment=authors_pipeline            # about 10 min on 2 cores
# Compare with experiment=paper_fig3 (docs/results.md, "The authors' image pipeline").
defaults:
  - override /readout: memory

trials: 20
camera:
  render_size: 256
vision:
  interpolation: linear

hydra:
  sweeper:
    grids:
      - encoder: flyhash
        encoder.kappa: 0.05
        encoder.n_kc: [250, 1000, 4000, 16000]
      - encoder: lsh
        encoder.n_kc: [250, 1000, 4000, 16000]
      - encoder: perfect
