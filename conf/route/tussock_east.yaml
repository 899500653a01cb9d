# A planned route of world=tussocks (its trail mbnav.sim.tussocks.TRAILS["tussock_east"]): the
# waypoints are planned on the chosen world and seed by plan_route at the paper's v_train; about
# 9.1 m with three turns, 26 s of training, through a trail the world keeps free of tussocks.
defaults:
  - /schema_route_route@_here_
  - _self_

name: tussock_east
train_name: null   # null: learn this route's views; a route name: learn that route's instead
seed: null         # route=random only: the seed its route is drawn from
length: null       # route=random only: its length (m)
