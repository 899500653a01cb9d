# @package _global_
# The suite's tuning split: world seeds 0-4 x route seeds 0-9 (50 instances per world). The only
# split any decision about worlds, routes or defaults may rest on.
#   python -m mbnav.run -m experiment=suite suite=tuning
hydra:
  sweeper:
    params:
      world: apartment_textured,tussocks
      world.seed: range(0,5)
      route.seed: range(0,10)
