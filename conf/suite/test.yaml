# @package _global_
# The suite's test split: 20 instances per world, world seeds 100-119 with one random route each
# (route.seed = world.seed), in the textured apartment and in the tussock field. Measured, never
# tuned on: no world, route generator or default is changed because of its results.
#   python -m mbnav.run -m experiment=suite                 # suite=test is the default
route:
  seed: ${world.seed}
hydra:
  sweeper:
    params:
      world: apartment_textured,tussocks
      world.seed: range(100,120)
