# A second full route (mbnav.nav.ROUTES["dining_sofa"]): start (0.60, 0.95) heading west, 0.90 m
# west, one 90° left turn of radius 0.9 m, 1.55 m south to (-1.20, -1.50). Start and end are
# 3.04 m apart; a blind robot ends 3.0-3.1 m from the end. Used by the world-fitness check.
defaults:
  - /schema_route_route@_here_
  - _self_

name: dining_sofa
train_name: null   # null: learn this route's views; a route name: learn that route's instead
seed: null         # route=random only: the seed its route is drawn from
length: null       # route=random only: its length (m)
