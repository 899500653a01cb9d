"""The library layer under the commands: compose the app's config, build the model, the
simulation and the route, and run the trials into a run folder. No Hydra entry point: the
commands (:mod:`mbnav.cli`), the fitness check, the benchmarks, the measurements, the Gymnasium
environment and the notebooks all import this.

    >>> from mbnav.experiment import build_model, compose
    >>> model = build_model(compose(["encoder=lsh", "encoder.n_kc=500"]), n_pn=726, seed=0)
    >>> model.encoder.n_out
    500

``run(cfg, run_dir)`` trains on the route and runs (or resumes) ``cfg.trials`` trials, returning
``{"run_dir", "rows", "summary", "computed"}``; ``check_first(cfg)`` refuses, in one line, what
can be refused before anything is made.
"""

from mbnav.experiment.build import (
                                    build_model,
                                    build_route,
                                    build_sim,
                                    build_steering,
                                    scaled_route,
                                    training_views,
                                    v_test_for,
)
from mbnav.experiment.checks import check_first
from mbnav.experiment.compose import (
                                    CONF_DIR,
                                    cache_dir,
                                    compose,
                                    config_defaults,
                                    trial_params,
                                    world_options,
)
from mbnav.experiment.trials import run

__all__ = ["CONF_DIR", "build_model", "build_route", "build_sim", "build_steering", "cache_dir",
           "check_first", "compose", "config_defaults", "run", "scaled_route", "v_test_for",
           "trial_params", "training_views", "world_options"]
