# @package _global_
# The paper's Fig. 3 grid: success rate against N_KC for FlyHash (kappa 0.05, 0.1, 0.5) and LSH,
# plus perfect memory (which has no N_KC), stored-memory readout, 100 trials per configuration.
#   python -m mbnav.run -m experiment=paper_fig3                 # 33 jobs on joblib, all cores
#   python -m mbnav.run -m experiment=paper_fig3 trials=20       # fewer trials per job
#   python -m mbnav.run -m experiment=paper_fig3 hydra/launcher=submitit_slurm
# The jobs are the union of three grids (hydra/sweeper=grids, hydra_plugins/mbnav_sweeper), so every job
# is a valid config: 3 x 8 FlyHash + 8 LSH + 1 perfect memory = 33 jobs.
# Results: outputs/multirun/paper_fig3/<overrides>/ ; mbnav.analysis.load_results() joins them.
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
