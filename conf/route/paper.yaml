# The paper's route, as the authors drove it in Rs_int (mbnav.nav.ROUTES["paper"]): start
# (-1.0, -0.2) heading east, 125 periods of 0.1 s at 0.348 m/s curving right past the sofa's east
# end, ending heading south at (0.72, -3.07); 4.35 m, 25 views every 0.5 s. Driven at
# trial.v_train for training.
defaults:
  - /schema_route_route@_here_
  - _self_

name: paper
train_name: null   # null: learn this route's views; a route name: learn that route's instead
seed: null         # route=random only: the seed its route is drawn from
length: null       # route=random only: its length (m)
