# @package _global_
# The controls that bound route following: what a perfect memory achieves, what happens without
# visual steering, and what a memory of the wrong route does (results: docs/controls.md).
#   python -m mbnav.run -m experiment=controls                  # 9 jobs x 20 trials on joblib
#   python -m mbnav.run -m experiment=controls world.seed=0 trials=2   # a quick look, 3 jobs
# Each control runs on world seeds 0, 1 and 2 (the world's random colours and decor):
#   perfect memory      encoder=perfect at the default gain (3.97 rad/s): the upper bound
#   blind               steering.alpha=0: drives the route's start heading straight on
#   memory of another route   route.train_name=kitchen_bedroom: the model learns the views of
#                       route `kitchen_bedroom` (whose end lies 3.9 m from the paper route's)
#                       but starts at route.name's start (the paper route) and is scored
#                       against its end. (`living` ends 1.7 m from it: inside the 2 m radius.)
# Results: outputs/multirun/controls/<overrides>/ ; mbnav.analysis.load_results() joins them.
defaults:
  - override /encoder: perfect
  - override /readout: memory

trials: 20

hydra:
  sweeper:
    grids:
      - world.seed: [0, 1, 2]
      - world.seed: [0, 1, 2]
        steering.alpha: 0.0
      - world.seed: [0, 1, 2]
        route.train_name: kitchen_bedroom
