# Hydra's basic (cartesian) sweeper, plus `grids`: a list of grids whose jobs are concatenated,
# so that one sweep may hold models with different keys (LSH has no kappa, perfect memory no
# n_kc). A command-line override of a key that grids name replaces it in those grids only;
# other command-line overrides (trials=20) join every grid.
# order: longest_first starts the jobs by decreasing estimated run time (LSH at large n_kc
# first), so they do not finish alone at the end; given keeps the grids' order. Job folders are
# named by their overrides either way. See hydra_plugins/mbnav_sweeper/__init__.py.
_target_: hydra_plugins.mbnav_sweeper.GridsSweeper   # Hydra finds plugins in hydra_plugins/
max_batch_size: null
params: null
grids: []
order: longest_first
