"""mbnav: insect-inspired visual route following with mushroom-body models.

Layers, dependencies pointing one way (tests/app/test_layers.py checks them and that no import
cycle exists)::

    cli, env  ->  measure  ->  experiment  ->  nav  ->  models, sim  ->  config, io, results, ...
                                 analysis (result files only)  ->  config, io, results, ...

- :mod:`mbnav.cli`: the commands (``python -m mbnav.run|report|replay|diagnose|fitness``; the
  modules ``mbnav.run`` etc. are their entry shims) and the ``grids`` sweeper in
  ``hydra_plugins``; :mod:`mbnav.env`: the Gymnasium environment, a second front end. Nothing
  else imports :mod:`mbnav.cli`.
- :mod:`mbnav.measure`: measurements that run models or the simulator for figures and tables,
  and :mod:`mbnav.fitness`, the world-fitness check; both use the library below.
- :mod:`mbnav.experiment`: the library under the commands: compose a config, build the model,
  sim and route, run a folder's trials; :func:`mbnav.config.validate` (the whole composed
  config, checked against the worlds and the models) sits here too.
- :mod:`mbnav.nav`: the closed loop (vision, training, steering, routes, the trial).
- :mod:`mbnav.models`: the mushroom-body models (torch; no Hydra, no PyBullet);
  :mod:`mbnav.sim`: the PyBullet world, robot and camera (no torch, no nav).
- :mod:`mbnav.analysis`: tables and figures from result files (no torch, no PyBullet).
- At the bottom: :mod:`mbnav.config` (rules, schema, error wording), :mod:`mbnav.io` (atomic
  files), :mod:`mbnav.run_folder` (every file of a run folder), :mod:`mbnav.results` (a trial's
  parameters, the summary), :mod:`mbnav.theory`, :mod:`mbnav.parallel` (the process pool).
"""

__version__ = "0.1.0"

#: The world that experiments, benchmarks and ``mbnav.sim.Simulation`` use unless told otherwise
#: (conf/world/apartment_textured.yaml); ``"apartment"`` is the same layout in flat colours.
#: Here, not in ``mbnav.sim``, so that naming it imports no PyBullet.
DEFAULT_WORLD = "apartment_textured"
