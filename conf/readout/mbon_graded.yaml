# One MBON with graded, saturating depression: w = (1 - learning_rate)^min(c, 2^weight_bits - 1)
# for a KC active in c learned views; weight_bits bits a weight (memory weight_bits * N_KC).
_target_: mbnav.models.MBON
n_kc: ???
learning_rate: 0.5
weight_bits: 2
