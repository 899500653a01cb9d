# Conventional (sign) LSH: dense Gaussian PN->KC projection, then Heaviside (kappa ~ 0.5).
# Keys = mbnav.models.LSH's arguments; n_pn and seed are set at run time.
defaults:
  - /schema_encoder_lsh@_here_
  - _self_

_target_: mbnav.models.LSH
n_pn: ???
n_kc: 8000
seed: ???
# true: the signs of the exact W.x, the same on every machine; false (the results pages): the
# float32 product's signs, which can differ from CPU to CPU where W.x is within rounding of 0.
exact_signs: false
