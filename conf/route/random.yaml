# A random route (mbnav.nav.routes.random_route): drawn reproducibly from route.seed in the chosen
# world and world seed with the planner (collision-free with the robot's footprint and 0.10 m
# clearance, turns both ways, no self-crossing), planned at the paper's v_train and scaled to
# trial.v_train like every route. docs/routes.md.
defaults:
  - /schema_route_route@_here_
  - _self_

name: random
train_name: null   # null: learn this route's views; a route name: learn that route's instead
seed: 0            # an integer: the same (world, world.seed, route.seed) gives the same route
length: null       # m: a number or a [min, max] range; null: the world's default (apartment
                   # 3-8 m, tussocks 6-20 m)
