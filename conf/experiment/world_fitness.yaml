# @package _global_
# The trial noise of the world fitness check (python -m mbnav.fitness, docs/world_fitness.md):
# the start pose's 5 cm as in conf/config.yaml, a start heading of exactly 2 degrees, and no
# omega noise, so that a cell's outcome depends on the world alone. Every model of the check is
# composed with this experiment (mbnav.fitness.model_config); a single run with the check's noise:
#   python -m mbnav.run experiment=world_fitness encoder=perfect readout.metric=cosine
noise:
  start_heading: 0.03490658503988659   # rad: math.radians(2.0)
  motor: 0.0
