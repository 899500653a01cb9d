# One plastic MBON: KC->MBON weights start at 1 and are depressed (by learning_rate) for KCs
# active in a training view; novelty = sum_j w_j y_j. n_kc = the encoder's n_out, set at run time.
defaults:
  - /schema_readout_mbon@_here_
  - _self_

_target_: mbnav.models.MBON
n_kc: ???
learning_rate: 1.0
weight_bits: null   # bits a weight: null = binary at learning_rate 1, else 32-bit floats
