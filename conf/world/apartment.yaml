# The PyBullet apartment laid out on iGibson Rs_int's coordinates (mbnav.sim), in flat colours.
# seed draws the world's layout details and colours (world.seed=3).
defaults:
  - /schema_world_world@_here_
  - _self_

name: apartment
seed: 0
texture_contrast: null   # flat colours: the texture keys belong to world=apartment_textured
texel_size: null
n_tussocks: null         # the tussock field's knobs belong to world=tussocks
density: null
skyline_radius: null
