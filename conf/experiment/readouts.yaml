# @package _global_
# Stored memory against every MBON readout variant, on the same FlyHash codes and start poses:
#   stored memory, views every 0.5 s (25 views on a 12 s route) and every 0.1 s (equal views)
#   MBON, views every 0.5 s and 0.1 s; graded MBON (rate 0.5, 2 bits a weight), views every 0.1 s
#   opponent MBONs (repulsive = views turned +-45 deg), views every 0.5 s and 0.1 s
#   bilateral MBONs (one per eye); scanning MBON (7 headings over 60 deg every 5 periods)
# each at kappa in {0.05, 0.1} x N_KC in {1000, 4000, 16000}: 9 x 6 = 54 jobs.
#   python -m mbnav.run -m experiment=readouts                      # 100 trials a job
#   python -m mbnav.run -m experiment=readouts trials=20 encoder.kappa=0.05   # a quicker screen
# Table and figure: notebooks/memory_vs_mbon.ipynb with MBNAV_RESULTS=outputs/multirun/readouts
# (mbnav.analysis.readout_table / plot_readouts).
defaults:
  - override /encoder: flyhash

trials: 100

hydra:
  sweeper:
    grids:
      - readout: [memory, mbon]
        trial.snapshot_interval: [0.5, 0.1]
        encoder.kappa: [0.05, 0.1]
        encoder.n_kc: [1000, 4000, 16000]
      - readout: mbon_graded
        trial.snapshot_interval: 0.1
        encoder.kappa: [0.05, 0.1]
        encoder.n_kc: [1000, 4000, 16000]
      - readout: mbon_opponent
        trial.snapshot_interval: [0.5, 0.1]
        encoder.kappa: [0.05, 0.1]
        encoder.n_kc: [1000, 4000, 16000]
      - readout: [mbon_bilateral, mbon_scan]
        encoder.kappa: [0.05, 0.1]
        encoder.n_kc: [1000, 4000, 16000]
