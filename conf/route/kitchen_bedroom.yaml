# The package's earlier stand-in for the paper's route (mbnav.nav.ROUTES["kitchen_bedroom"]): start
# (-0.20, 0.90) heading west past the kitchen counter, a 90° left turn of radius 0.9 m through the
# bedroom doorway, 1.6 m south to (-2.85, -1.60); 4.76 m at 0.397 m/s, 25 views.
defaults:
  - /schema_route_route@_here_
  - _self_

name: kitchen_bedroom
train_name: null   # null: learn this route's views; a route name: learn that route's instead
seed: null         # route=random only: the seed its route is drawn from
length: null       # route=random only: its length (m)
