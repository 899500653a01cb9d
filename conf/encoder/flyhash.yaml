# FlyHash (Dasgupta et al. 2017): sparse binary PN->KC projection W_ij ~ Bernoulli(fan_in/n_pn),
# then k-winners-take-all with k = kappa * n_kc. Keys = mbnav.models.FlyHash's arguments.
# n_pn (726 PNs of one eye field) and seed (run seed + trial index) are set at run time.
defaults:
  - /schema_encoder_flyhash@_here_
  - _self_

_target_: mbnav.models.FlyHash
n_pn: ???
n_kc: 8000
kappa: 0.1
fan_in: 10.0
seed: ???
