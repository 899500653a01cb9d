# The same apartment with every surface textured (mbnav.sim.textures): plaster walls, wooden floor
# boards, books on the shelves, fabric, wood grain, leaves, and scikit-image's photographs as the
# pictures. seed draws the layout details, colours and textures (world.seed=3).
defaults:
  - /schema_world_world@_here_
  - _self_

name: apartment_textured
seed: 0
texture_contrast: 1.0    # scales every pattern: 0 = flat colours drawn through the atlas, <= 3
texel_size: 0.02         # metres per texel of the texture atlas, in [0.005, 0.2]
n_tussocks: null         # the tussock field's knobs belong to world=tussocks
density: null
skyline_radius: null
