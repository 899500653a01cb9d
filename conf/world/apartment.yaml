# The PyBullet apartment laid out on iGibson Rs_int's coordinates (mbnav.sim).
# seed draws the world's layout details and textures (world.seed=3).
defaults:
  - /schema_world_world@_here_
  - _self_

name: apartment
seed: 0
