# A short second route in the living room (mbnav.nav.ROUTES["living"]): 1.2 m south, a 90° left
# turn of radius 0.5 m, 1.2 m east; about 3.2 m. Quick runs.
defaults:
  - /schema_route_route@_here_
  - _self_

name: living
train_name: null   # null: learn this route's views; a route name: learn that route's instead
seed: null         # route=random only: the seed its route is drawn from
length: null       # route=random only: its length (m)
