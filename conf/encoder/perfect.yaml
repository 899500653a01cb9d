# Perfect memory: the encoder is the identity, the pixels themselves are stored.
# Keys = mbnav.models.PerfectMemory's arguments; n_pn is set at run time.
defaults:
  - /schema_encoder_perfect@_here_
  - _self_

_target_: mbnav.models.PerfectMemory
n_pn: ???
