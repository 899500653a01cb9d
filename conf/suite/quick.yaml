# @package _global_
# Four instances of the test split per world (world seeds 100-103, route.seed = world.seed):
# the instances of experiment=suite_quick.
route:
  seed: ${world.seed}
hydra:
  sweeper:
    params:
      world: apartment_textured,tussocks
      world.seed: range(100,104)
