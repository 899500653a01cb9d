"""The one config package: every user-facing setting's rule, the one error helper, the schema.

Where each thing is:

- :mod:`mbnav.config.rules` (pure Python, no Hydra): :data:`FENCE`, the type and range of every
  numeric config key (``"camera.fov_deg"``, ...), :data:`CHOICES`, the allowed values of the
  string keys no constructor checks; :func:`fence` checks a value against its key's rule under
  the caller's own name (``fence("camera.fov_deg", fov, "fov_deg")``: ``Simulation``,
  ``Vision``, ``train``, the textured world, the fitness and diagnose options use it, so a
  range is written once); ``check_int`` / ``check_real`` / ``check_finite`` / ``check_kappa``
  for arguments that are no config key; and :func:`invalid` / :func:`fail`, the one helper every
  ``<name>=<value> is invalid: must be <allowed>`` of the package goes through
  (tests/app/test_config_rules.py walks mbnav/ for hand-built ones);
- :mod:`mbnav.config.validation`: :func:`validate`, the whole composed config before anything
  is built (unknown and deleted keys, run-time sizes, each key against :data:`FENCE`, the
  relations between keys, the model's memory);
- :mod:`mbnav.config.schema`: the structured-config dataclasses of ``conf/`` (types only; the
  values live in the YAML files) registered in Hydra's ConfigStore, ``OPTIONS`` (group, option,
  schema), and the resolvers of run-folder names;
- :mod:`mbnav.config.errors`: bad command-line input (Hydra's and OmegaConf's errors) as one line
  (:func:`~mbnav.config.errors.one_line`) and :func:`~mbnav.config.errors.is_bad_input`.

One source per default: a constructor's default for a value that ``conf/`` sets equals the
YAML's (tests/app/test_config_defaults.py: every ``_target_`` of conf/encoder, conf/readout and
conf/steering, ``Simulation`` and ``Camera`` against conf/config.yaml's robot, camera and
physics and its default world, ``Vision`` against ``vision``, each world's builder against
conf/world/<name>.yaml).

Importing ``mbnav.config`` imports no Hydra (the models use its rules); ``validate``,
``Config`` and ``OPTIONS`` load the Hydra parts on first use.
"""

from mbnav.config.rules import (
    CHOICES,
    FENCE,
    SEED_MAX,
    Int,
    NonNeg,
    Pos,
    Rule,
    check_finite,
    check_int,
    check_kappa,
    check_real,
    fail,
    fence,
    invalid,
)

__all__ = ["CHOICES", "FENCE", "SEED_MAX", "Int", "NonNeg", "Pos", "Rule", "check_finite",
           "check_int", "check_kappa", "check_real", "fail", "fence", "invalid", "validate"]

_LAZY = {"validate": "mbnav.config.validation", "Config": "mbnav.config.schema",
         "OPTIONS": "mbnav.config.schema"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'mbnav.config' has no attribute {name!r}")
