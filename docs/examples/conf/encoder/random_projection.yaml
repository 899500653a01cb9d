# The encoder of mymodel.py as a group option: `encoder=random_projection` once this folder is on
# Hydra's search path (hydra.searchpath=[file://conf]). Keys = RandomProjection's arguments;
# n_pn (pixels of one eye field) and seed (run seed + trial index) are set at run time.
_target_: mymodel.RandomProjection
n_pn: ???
n_kc: 2000
kappa: 0.1
seed: ???
