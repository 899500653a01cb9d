# Opponent MBONs (Le Moel & Wystrach 2020): the attractive MBON learns the route's middle fields,
# the repulsive one the middle fields rendered turned +-turn_deg at the same poses; novelty =
# (n_active + d_att - d_rep)/2. Memory 2*N_KC bits at rate 1.
_target_: mbnav.models.OpponentMBON
n_kc: ???
learning_rate: 1.0
turn_deg: 45.0
repulsive_learning_rate: null   # null = learning_rate
