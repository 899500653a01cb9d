# Bilateral MBONs: one MBON per eye; the left learns the left fields, the right the right fields of
# the same snapshots; each eye's novelty comes from its own MBON. Memory 2*N_KC bits at rate 1.
_target_: mbnav.models.BilateralMBON
n_kc: ???
learning_rate: 1.0
