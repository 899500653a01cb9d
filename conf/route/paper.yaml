# The paper's route: from the kitchen counter, through the bedroom doorway, into the bedroom
# (mbnav.nav.ROUTES["paper"]). Driven at trial.v_train for training.
defaults:
  - /schema_route_route@_here_
  - _self_

name: paper
