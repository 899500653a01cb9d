# Hydra's basic (cartesian) sweeper, plus `grids`: a list of grids whose jobs are concatenated,
# so that one sweep may hold models with different keys (LSH has no kappa, perfect memory no
# n_kc). Command-line sweeps apply to every grid and win over a grid's own value for that key.
# See mbnav/sweeper.py.
_target_: hydra_plugins.mbnav_sweeper.GridsSweeper   # = mbnav.sweeper (Hydra plugins must live there)
max_batch_size: null
params: null
grids: []
