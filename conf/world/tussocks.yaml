# An ant-like outdoor field (mbnav.sim.tussocks): flat grassy ground, a few hundred grass tussocks
# (0.1-0.4 m across, 0.1-0.6 m tall) and bushes (a third: 0.7-1.5 m across and tall, above the
# 0.6 m camera), trails kept free of them (route=tussock_east,
# route=tussock_north), a distant treeline skyline at every heading and open sky (no ceiling).
# seed draws the clutter, the skyline's panel order and every texture (world.seed=3).
defaults:
  - /schema_world_world@_here_
  - override /route@_global_.route: tussock_east   # this world's own default route; route=... wins
  - _self_

name: tussocks
seed: 0
texture_contrast: 1.0    # scales every pattern: 0 = flat colours drawn through the atlas, <= 3
texel_size: 0.04         # metres per texel of the atlas, in [0.005, 0.2] (an outdoor scale: 0.02 quadruples the atlas)
n_tussocks: 180          # clumps scattered over the 20 x 20 m field, in [1, 2000]
density: 0.3             # further clumps per m² in the 2 m bands along the trails, in [0, 5]
skyline_radius: 13.5     # m from the centre to the nearest treeline panels, in (10.5, 14]
