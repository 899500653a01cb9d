# InfoMax (Baddeley et al. 2012): one layer W (n_hidden x n_kc) trained on each training view by
# the infomax rule W += (learning_rate / n_kc) (W - (y + h) h^T W), h = W x, y = tanh(h), x the
# view standardised; novelty = sum_i |h_i|. Main use: encoder=perfect (x = the 726 pixels).
# Keys = InfoMax's arguments (mbnav.models.infomax).
defaults:
  - /schema_readout_infomax@_here_
  - _self_

_target_: mbnav.models.InfoMax
n_kc: ???            # input width = the encoder's n_out, set at run time
seed: ???            # W's random start: the trial's seed (seed + trial), set at run time
n_hidden: null       # hidden units N_H; null = n_kc (as many as inputs)
learning_rate: 0.002 # eta; keep eta * n_hidden below ~2, below ~0.25 for n_hidden <= 4 (W
                     # diverges above: the error names a rate that keeps W finite)
passes: 1            # updates per training view
