# Conventional (sign) LSH: dense Gaussian PN->KC projection, then Heaviside (kappa ~ 0.5).
# Keys = mbnav.models.LSH's arguments; n_pn and seed are set at run time.
defaults:
  - /schema_encoder_lsh@_here_
  - _self_

_target_: mbnav.models.LSH
n_pn: ???
n_kc: 8000
seed: ???
# true (the default): the signs of the exact W.x, the same on every machine (a compiled int8 pass
# over W with a rigorous error bound per row decides almost all of them, the rest are summed
# exactly; the MB step takes 0.25-0.4x the float32 product's time at 4000-32,000 KCs,
# benchmarks/bench_lsh.py). false: the float32 product's signs, which can differ from CPU to CPU
# where W.x is within rounding of 0. The results pages made before true became the default were
# run with false: their folders record encoder.exact_signs=false and resume as themselves with
# encoder.exact_signs=false (a plain rerun, now true, is refused); a folder older than the key
# counts as false too (mbnav.results.upgraded).
exact_signs: true
